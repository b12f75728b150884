#include "funnelfc/sim/runner.hpp"

#include <chrono>
#include <cmath>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>

#include "funnelfc/hal/host/lockstep_board.hpp"
#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/sim/recorder.hpp"
#include "funnelfc/task/control_task.hpp"

namespace funnelfc::sim {
namespace {

using Clock = std::chrono::steady_clock;

std::array<float, 3> toFloat(const Eigen::Vector3d& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

std::string show(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

std::string startErrorLine(const Scenario& sc, const task::TaskConfig& cfg, task::TaskError error,
                           const control::ChainStartResult& start) {
  const std::string head = sc.source.string() + ": ";
  switch (error) {
    case task::TaskError::InvalidRate:
      return head + "field 'controller.control_rate_hz': value " + std::to_string(cfg.rate_hz) +
             " is not allowed (expected a rate in [250, 8000] Hz)";
    case task::TaskError::SensorUnavailable:
    case task::TaskError::NonFiniteInput:
      return head + "field 'initial': the initial state is not finite (expected finite numbers)";
    case task::TaskError::InitialErrorOutsideFunnel: {
      const char* ch = kChannelNames[start.channel];
      const float delta0 = cfg.controller.gains[start.channel].funnel.delta0;
      if (start.result == control::StartResult::NonFiniteError) {
        return head + "channel " + ch + ": the initial error is not finite (expected a finite initial state)";
      }
      return head + "field 'gains." + ch + ".delta0': value " + show(delta0) +
             " is not allowed (expected > |e(0)| = " + show(std::fabs(start.error)) +
             "; raise it or set controller.widen_initial_funnel = true)";
    }
    case task::TaskError::None:
    default:
      return head + "the control task did not start";
  }
}

void writeJsonAtomically(const std::filesystem::path& path, const nlohmann::json& j) {
  std::filesystem::path tmp = path;
  tmp += ".partial";
  {
    std::ofstream out(tmp);
    out << j.dump(2) << '\n';
    if (!out) {
      throw RunError(tmp.string() + ": cannot write");
    }
  }
  std::filesystem::rename(tmp, path);
}

template <class Sink>
RunMetrics runLoop(const Scenario& sc, const RunOptions& opt, const task::TaskConfig& cfg, Sink& sink,
                   CsvRecorder* recorder) {
  PlantEnvironment env;
  double onset = -1.0;
  if (opt.faults && !sc.faults.steps.empty()) {
    env.efficiency = &sc.faults;
    onset = sc.faults.steps.front().time_s;
  }
  if (opt.disturbances && !sc.disturbances.terms.empty()) {
    env.disturbance = &sc.disturbances;
    for (const DisturbanceTerm& d : sc.disturbances.terms) {
      onset = onset < 0.0 ? d.start_s : std::min(onset, d.start_s);
    }
  }

  hal::host::LockstepBoard<Sink> board(sink);
  task::ControlTask<hal::host::LockstepBoard<Sink>> control_task(board);
  const task::TaskError configured = control_task.configure(cfg);
  if (configured != task::TaskError::None) {
    throw RunError(startErrorLine(sc, cfg, configured, {}));
  }
  Plant plant(sc.plant, sc.initial);
  board.clock().setUs(0);
  board.sensors().set(sampleFromPlant(plant.state(), 0));
  const task::TaskError started = control_task.arm();
  if (started != task::TaskError::None) {
    throw RunError(startErrorLine(sc, cfg, started, control_task.startResult()));
  }

  const std::uint64_t period_us = control_task.periodUs();
  const double period_s = static_cast<double>(period_us) * 1e-6;
  const auto steps = static_cast<std::uint64_t>(std::llround(sc.duration_s / period_s));
  if (steps == 0) {
    throw RunError(sc.source.string() + ": field 'scenario.duration_s': value " + showNumber(sc.duration_s) +
                   " is not allowed (expected at least one control period, " + showNumber(period_s) + " s)");
  }
  double position_delta_inf = 1e300;
  for (std::size_t c = 0; c < 3; ++c) {
    position_delta_inf = std::min(position_delta_inf, static_cast<double>(cfg.controller.gains[c].funnel.delta_inf));
  }
  MetricsAccumulator metrics(onset, position_delta_inf, period_s);

  const auto t0 = Clock::now();
  auto next_report = t0 + std::chrono::seconds(1);
  RotorArray omega{};
  for (std::uint64_t k = 0; k < steps; ++k) {
    const std::uint64_t now_us = k * period_us;
    const double t = static_cast<double>(now_us) * 1e-6;
    board.clock().setUs(now_us);
    board.sensors().set(sampleFromPlant(plant.state(), now_us));
    if (recorder != nullptr) {
      const RotorArray rho = env.efficiency != nullptr ? env.efficiency->evaluate(t) : RotorArray{1.0, 1.0, 1.0, 1.0};
      recorder->annotate({static_cast<float>(rho[0]), static_cast<float>(rho[1]), static_cast<float>(rho[2]),
                          static_cast<float>(rho[3])});
      recorder->waitForRoom();
    }
    control_task.step();
    metrics.add(control_task.snapshot());
    const hal::MotorCommand& cmd = board.motors().latest();
    for (std::size_t i = 0; i < 4; ++i) {
      omega[i] = cmd.rotor_speed_rad_s[i];
    }
    plant.step(omega, t, period_s, sc.plant_substeps, env);
    if (opt.progress && (k & 1023U) == 0 && Clock::now() >= next_report) {
      opt.progress(t, sc.duration_s);
      next_report += std::chrono::seconds(1);
    }
  }
  RunMetrics m;
  metrics.finish(m);
  m.wall_time_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return m;
}

}  // namespace

hal::SensorSnapshot sampleFromPlant(const PlantState& state, std::uint64_t timestamp_us) {
  hal::SensorSnapshot s{};
  s.timestamp_us = timestamp_us;
  s.position_m = toFloat(state.position);
  s.velocity_m_s = toFloat(state.velocity);
  s.attitude_rad = toFloat(state.attitude);
  s.attitude_rate_rad_s = toFloat(state.attitude_rate);
  return s;
}

RunResult runScenario(const Scenario& sc, const RunOptions& opt) {
  task::TaskConfig cfg = sc.task;
  if (opt.switching) {
    cfg.controller.settings.switching = *opt.switching;
  }
  if (!opt.out_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(opt.out_dir, ec);
    if (ec || !std::filesystem::is_directory(opt.out_dir)) {
      throw RunError(opt.out_dir.string() + ": cannot create the run folder (" +
                     (ec ? ec.message() : std::string("a file is in the way")) + ")");
    }
    // A new run replaces the folder's results: an earlier run's files must not pass for this one's.
    for (const char* name : {"metrics.json", "metrics.json.partial", "telemetry.csv", "telemetry.csv.partial"}) {
      std::filesystem::remove(opt.out_dir / name, ec);
    }
  }
  const auto t0 = Clock::now();
  RunResult result;
  std::unique_ptr<CsvRecorder> recorder;  // on the heap: its queue is megabytes
  if (!opt.out_dir.empty()) {
    if (opt.write_csv) {
      try {
        recorder = std::make_unique<CsvRecorder>(opt.out_dir / "telemetry.csv");
      } catch (const std::runtime_error& e) {
        throw RunError(e.what());
      }
    }
  }
  if (recorder) {
    result.metrics = runLoop(sc, opt, cfg, *recorder, recorder.get());
    if (!recorder->close()) {
      throw RunError((opt.out_dir / "telemetry.csv").string() + ": write failed");
    }
    result.csv_rows = recorder->rows();
  } else {
    hal::host::NullTelemetry sink;
    result.metrics = runLoop(sc, opt, cfg, sink, nullptr);
  }
  RunMetrics& m = result.metrics;
  m.wall_time_s = std::chrono::duration<double>(Clock::now() - t0).count();
  m.realtime_factor = m.wall_time_s > 0.0 ? sc.duration_s / m.wall_time_s : 0.0;
  m.scenario = sc.name;
  m.switching = switchingName(cfg.controller.settings.switching);
  m.duration_s = sc.duration_s;
  m.control_rate_hz = cfg.rate_hz;
  if (!opt.out_dir.empty()) {
    writeJsonAtomically(opt.out_dir / "metrics.json", m.toJson());
  }
  return result;
}

}  // namespace funnelfc::sim
