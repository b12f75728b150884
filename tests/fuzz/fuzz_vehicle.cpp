// libFuzzer harness: a vehicle (board) file, read by sim::loadVehicle.
//
// loadVehicle reads a path, so each input is written to a scratch file in memory first. The API's error path is
// sim::ConfigError (one line); anything else that escapes is a finding, and so is a loaded vehicle whose task
// configuration task::validateConfig refuses.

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

const fuzz::ScratchDir& scratch() {
  static const fuzz::ScratchDir dir;
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path file = scratch().path() / "vehicle.toml";
  fuzz::writeFile(file, std::span(data, size));
  try {
    const sim::VehicleConfig vehicle = sim::loadVehicle(file);
    funnelfc::task::TaskConfig flown = vehicle.task;  // what the vehicle flies: its numbers under its variant
    flown.controller = funnelfc::control::withVariant(flown.controller, vehicle.variant);
    if (!funnelfc::task::validateConfig(flown).ok()) {
      fuzz::finding("loadVehicle accepted a task configuration that task::validateConfig refuses");
    }
  } catch (const sim::ConfigError&) {
    // The documented error: one line naming the field, the value and what is allowed.
  }
  return 0;
}
