// Benchmarks of the control chain, the plant, the CSV recorder and the whole SITL loop.

#include <benchmark/benchmark.h>

#include <cmath>

#include <filesystem>

#include "funnelfc/control/control_chain.hpp"
#include "funnelfc/sim/recorder.hpp"
#include "funnelfc/sim/runner.hpp"
#include "funnelfc/sim/scenario.hpp"

namespace {

const std::filesystem::path kPaper = std::filesystem::path(FUNNELFC_SOURCE_DIR) / "sim_host/scenarios/paper.toml";

const funnelfc::sim::Scenario& paper() {
  static const funnelfc::sim::Scenario scenario = funnelfc::sim::loadScenario(kPaper);
  return scenario;
}

/// One control-chain period (position loop, attitude reference, command filter, attitude loop, mixer) on
/// states taken along the paper reference, 1 ms apart.
void BM_ControlChainStep(benchmark::State& state) {
  using namespace funnelfc::control;
  const funnelfc::task::TaskConfig& cfg = paper().task;
  ControlChain chain;
  chain.configure(cfg.controller);
  VehicleState vs;
  vs.position = {1.001F, 0.0F, 1.0F};
  (void)chain.start(0.0F, vs, cfg.trajectory);
  ChainOutput out;
  ChainStatus status;
  float t = 0.0F;
  for (auto _ : state) {
    t += 1e-3F;
    vs.position = {std::cos(0.5F * t) + 1e-3F, std::sin(0.5F * t), 1.0F + 0.1F * t};
    vs.velocity = {-0.5F * std::sin(0.5F * t), 0.5F * std::cos(0.5F * t), 0.1F};
    vs.attitude = {0.01F, -0.02F, 0.2F * std::sin(0.1F * t)};
    vs.attitude_rate = {0.001F, 0.002F, 0.02F};
    benchmark::DoNotOptimize(vs);
    chain.update(t, 1e-3F, vs, cfg.trajectory, out, status);
    benchmark::DoNotOptimize(out);
    if (t > 60.0F) {
      t = 0.0F;
    }
  }
}
BENCHMARK(BM_ControlChainStep);

/// One 1 ms plant period (4 RK4 substeps) with the paper's faults and disturbances active.
void BM_PlantPeriod(benchmark::State& state) {
  using namespace funnelfc::sim;
  Plant plant(paper().plant);
  PlantEnvironment env{&paper().disturbances, &paper().faults};
  const RotorArray omega{990.0, 990.0, 990.0, 990.0};
  double t = 41.0;
  int period = 0;
  for (auto _ : state) {
    plant.step(omega, t, 1e-3, paper().plant_substeps, env);
    benchmark::DoNotOptimize(plant.state());
    t += 1e-3;
    if (++period == 200) {  // open loop: restart before the disturbance spins the vehicle up
      plant = Plant(paper().plant);
      period = 0;
    }
  }
}
BENCHMARK(BM_PlantPeriod);

/// One telemetry.csv row in a stream (CsvRowFormatter, as the recorder formats), worst case: every value of the
/// row differs from the previous row's, so no cell is reused. In the paper run about a quarter of the cells hold
/// still from one row to the next and cost nothing; the closed-loop benchmark below shows the real mix.
void BM_CsvRow(benchmark::State& state) {
  funnelfc::sim::RecordRow row{};
  row.snapshot.time_s = 41.237F;
  for (std::size_t i = 0; i < 6; ++i) {
    row.snapshot.error[i] = 1.234567e-3F * static_cast<float>(i + 1);
    row.snapshot.delta[i] = 0.05F + 0.01F * static_cast<float>(i);
    row.snapshot.xi[i] = -0.0247F * static_cast<float>(i);
    row.snapshot.surface[i] = 0.1357F * static_cast<float>(i);
    row.snapshot.reference[i] = 0.98765F * static_cast<float>(i);
  }
  row.snapshot.position_m = {0.987F, 0.1234F, 5.1237F};
  row.snapshot.attitude_rad = {0.0123F, -0.0456F, 0.1789F};
  row.snapshot.motors.rotor_speed_rad_s = {1034.5F, 1012.25F, 1075.125F, 1101.0625F};
  row.snapshot.motors.normalized = {0.7389F, 0.723F, 0.7679F, 0.7864F};
  row.truth.efficiency = {0.85F, 0.8F, 0.75F, 0.7F};
  // Two rows whose every cell differs (each float one ulp apart, every counter and flag changed), alternated.
  funnelfc::sim::RecordRow other = row;
  auto nudge = [](auto& values) {
    for (float& v : values) {
      v = std::nextafter(v, 1e30F);
    }
  };
  other.snapshot.time_s = std::nextafter(row.snapshot.time_s, 1e30F);
  other.snapshot.mode = funnelfc::hal::TaskMode::Failsafe;
  nudge(other.snapshot.position_m);
  nudge(other.snapshot.attitude_rad);
  nudge(other.snapshot.reference);
  nudge(other.snapshot.error);
  nudge(other.snapshot.delta);
  nudge(other.snapshot.xi);
  nudge(other.snapshot.surface);
  nudge(other.snapshot.accel_cmd_m_s2);
  other.snapshot.thrust_n = std::nextafter(row.snapshot.thrust_n, 1e30F);
  nudge(other.snapshot.torque_nm);
  nudge(other.snapshot.motors.rotor_speed_rad_s);
  nudge(other.snapshot.motors.normalized);
  nudge(other.truth.efficiency);
  other.snapshot.funnel_events = 1;
  other.snapshot.funnel_event_mask = 1;
  other.snapshot.saturated = 1;
  funnelfc::sim::CsvRowFormatter csv;
  char buffer[funnelfc::sim::kMaxCsvRowChars];
  bool flip = false;
  for (auto _ : state) {
    benchmark::DoNotOptimize(csv.format(flip ? other : row, buffer, sizeof buffer));
    benchmark::ClobberMemory();
    flip = !flip;
  }
}
BENCHMARK(BM_CsvRow);

/// The whole 80 s paper scenario in lockstep SITL, telemetry.csv and metrics.json written. The time is the
/// runner's own wall time (what funnel-sim reports): from the start of the run to metrics.json written, without
/// removing the previous iteration's files from the run folder.
void BM_ClosedLoopPaper(benchmark::State& state) {
  const bool csv = state.range(0) != 0;
  const std::filesystem::path out = std::filesystem::temp_directory_path() / "funnelfc_bench_run";
  double factor = 0.0;
  for (auto _ : state) {
    funnelfc::sim::RunOptions options;
    options.out_dir = out;
    options.write_csv = csv;
    const funnelfc::sim::RunResult result = funnelfc::sim::runScenario(paper(), options);
    factor = result.metrics.realtime_factor;
    state.SetIterationTime(result.metrics.wall_time_s);
    benchmark::DoNotOptimize(result);
  }
  state.counters["realtime_factor"] = factor;
  std::filesystem::remove_all(out);
}
BENCHMARK(BM_ClosedLoopPaper)
    ->Arg(1)
    ->Arg(0)
    ->ArgName("csv")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3)
    ->UseManualTime();

}  // namespace

BENCHMARK_MAIN();
