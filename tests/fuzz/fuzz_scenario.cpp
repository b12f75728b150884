// libFuzzer harness: a scenario file, read by sim::loadScenario with the vehicle file it names.
//
// loadScenario reads a path, so each input is written to a scratch folder in memory laid out as the source tree
// is: <scratch>/sim_host/scenarios/fuzz.toml beside a valid vehicle file at
// <scratch>/board_configs/paper_quad/vehicle.toml (the paper quad's), so that the paper scenario's
// `vehicle = "../../board_configs/paper_quad/vehicle.toml"` is found, and `vehicle = "vehicle.toml"` too.
// The API's error path is sim::ConfigError (one line); anything else that escapes is a finding.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/sim/scenario.hpp"
#include "funnelfc/task/config_validation.hpp"
#include "fuzz_support.hpp"

namespace {

namespace fuzz = funnelfc::fuzz;
namespace sim = funnelfc::sim;

constexpr const char* kVehicleSource = "board_configs/paper_quad/vehicle.toml";

const fuzz::ScratchDir& scratch() {
  static const fuzz::ScratchDir dir;
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  fuzz::copySourceFile(kVehicleSource, scratch().path() / kVehicleSource);
  fuzz::copySourceFile(kVehicleSource, scratch().path() / "sim_host/scenarios/vehicle.toml");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path file = scratch().path() / "sim_host/scenarios/fuzz.toml";
  fuzz::writeFile(file, std::span(data, size));
  try {
    const sim::Scenario scenario = sim::loadScenario(file);
    // A loaded scenario is one a run may start from: what loadScenario promises of it.
    if (!(scenario.duration_s > 0.0) || !std::isfinite(scenario.duration_s)) {
      fuzz::finding("loadScenario accepted a duration that is not a finite number > 0");
    }
    if (scenario.plant_substeps < 1) {
      fuzz::finding("loadScenario accepted fewer than one plant substep");
    }
    if (!funnelfc::task::validateConfig(scenario.task).ok()) {
      fuzz::finding("loadScenario accepted a task configuration that task::validateConfig refuses");
    }
    (void)scenario.onsetS();
  } catch (const sim::ConfigError&) {
    // The documented error: one line naming the field, the value and what is allowed.
  }
  return 0;
}
