// An image's configuration, generated here as for the image (tools/vehicle_gen.py --scenario-settings,
// firmware/app/CMakeLists.txt) from FUNNELFC_IMAGE_SCENARIO (the realistic PIL scenario, the paper's law or the robust
// variant), against what SITL loads from the same scenario: the image flies what the host simulates, field for
// field, so funnel-sim --pil accepts it (and only it).

#include <gtest/gtest.h>

#include "funnelfc/generated/vehicle.hpp"
#include "funnelfc/sim/config_fingerprint.hpp"
#include "funnelfc/sim/scenario.hpp"
#include "funnelfc/task/config_fingerprint.hpp"

namespace funnelfc::test {
namespace {

const std::filesystem::path kScenario = std::filesystem::path(FUNNELFC_SOURCE_DIR) / FUNNELFC_IMAGE_SCENARIO;

TEST(ImageConfiguration, TheImageFliesTheConfigurationSitlLoadsFromItsScenario) {
  const sim::Scenario sc = sim::loadScenario(kScenario);
  // Every field (the host's 64-bit fingerprint serializes each one by name) and the wire's HELLO sections.
  EXPECT_EQ(sim::configFingerprint(vehicle::kTaskConfig), sim::configFingerprint(sc.task));
  EXPECT_EQ(task::fingerprintOf(vehicle::kTaskConfig), task::fingerprintOf(sc.task));
  EXPECT_EQ(vehicle::kTaskConfig.state_source, task::StateSource::Estimator);
  EXPECT_EQ(vehicle::kLawVariant, sc.variant);
  // The variant is in the numbers: the robust one's learning rates are the rule's, the paper's are zero.
  const control::ControllerConfig& c = vehicle::kTaskConfig.controller;
  EXPECT_EQ(c.yaw_rebase_rad > 0.0F, sc.variant == control::LawVariant::Robust);
  EXPECT_EQ(c.adaptation[control::kZ].bias_rate > 0.0F, sc.variant == control::LawVariant::Robust);
}

}  // namespace
}  // namespace funnelfc::test
