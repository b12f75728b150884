// Bad vehicle and scenario files are refused by loadScenario/loadVehicle with one ConfigError line naming the file,
// the full dotted field, the value and what is allowed (SPEC §6).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <functional>

#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/sim/scenario.hpp"
#include "scenario_files.hpp"

namespace funnelfc::sim {
namespace {

using test::isOneLineNaming;
using ::testing::AllOf;
using ::testing::AnyOf;
using ::testing::ContainsRegex;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

/// The ConfigError line for a file that must not load; a test failure when it loads or throws something else.
std::string configErrorOf(const std::function<void()>& load) {
  try {
    load();
  } catch (const ConfigError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw something other than ConfigError: " << e.what();
    return {};
  }
  ADD_FAILURE() << "loaded although the file is bad";
  return {};
}

class ScenarioFile : public test::ScenarioFiles {
 protected:
  /// Writes both files and loads the scenario (and through it the vehicle); returns the error line.
  std::string scenarioError() {
    const std::filesystem::path file = writeFiles();
    return configErrorOf([&] { (void)loadScenario(file); });
  }
  /// Writes both files and loads the vehicle alone; returns the error line.
  std::string boardError() {
    writeFiles();
    return configErrorOf([&] { (void)loadVehicle(vehiclePath()); });
  }
};

// --- The reference files load -----------------------------------------------------------------------------------

TEST(PaperScenario, LoadsWithTheReferenceRunsValues) {
  const Scenario sc = loadScenario(test::kPaperScenario);

  EXPECT_EQ(sc.name, "paper");
  EXPECT_DOUBLE_EQ(sc.duration_s, 80.0);
  EXPECT_EQ(sc.task.rate_hz, 1000U);
  EXPECT_EQ(sc.vehicle.name, "paper_quad");
  EXPECT_DOUBLE_EQ(sc.plant.mass_kg, 0.8);
  ASSERT_EQ(sc.faults.steps.size(), 1U);
  EXPECT_DOUBLE_EQ(sc.faults.steps[0].time_s, 40.0);
  EXPECT_THAT(sc.faults.steps[0].efficiency,
              ::testing::ElementsAre(::testing::DoubleEq(0.85), ::testing::DoubleEq(0.80), ::testing::DoubleEq(0.75),
                                     ::testing::DoubleEq(0.70)));
  ASSERT_EQ(sc.disturbances.terms.size(), 1U);
  const std::array<bool, 6> roll_pitch_yaw = {false, false, false, true, true, true};
  EXPECT_EQ(sc.disturbances.terms[0].channels, roll_pitch_yaw);
  EXPECT_DOUBLE_EQ(sc.disturbances.terms[0].start_s, 40.0);
  EXPECT_DOUBLE_EQ(sc.onsetS(), 40.0);
}

TEST_F(ScenarioFile, UneditedCopiesLoad) {
  const std::filesystem::path file = writeFiles();
  EXPECT_NO_THROW((void)loadScenario(file));
  EXPECT_NO_THROW((void)loadVehicle(vehiclePath()));
}

// --- Unknown keys: named, with the keys allowed there ------------------------------------------------------------

TEST_F(ScenarioFile, UnknownTopLevelKeyIsRefusedListingTheAllowedKeys) {
  scenario.set("", "colour", "\"red\"");
  EXPECT_THAT(scenarioError(), AllOf(isOneLineNaming(scenarioPath(), "colour", "unknown key", "allowed here:"),
                                     HasSubstr("scenario"), HasSubstr("faults"), HasSubstr("disturbances")));
}

TEST_F(ScenarioFile, UnknownKeyInScenarioTableIsRefusedListingTheAllowedKeys) {
  scenario.set("[scenario]", "durations_s", "3.0");
  EXPECT_THAT(scenarioError(),
              AllOf(isOneLineNaming(scenarioPath(), "scenario.durations_s", "unknown key", "allowed here:"),
                    HasSubstr("duration_s"), HasSubstr("plant_substeps")));
}

TEST_F(ScenarioFile, UnknownKeyInChannelGainsIsRefusedListingTheAllowedKeys) {
  scenario.set("[gains.x]", "alpah", "1.0");
  EXPECT_THAT(scenarioError(), AllOf(isOneLineNaming(scenarioPath(), "gains.x.alpah", "unknown key", "allowed here:"),
                                     HasSubstr("alpha"), HasSubstr("delta0")));
}

TEST_F(ScenarioFile, UnknownKeyInBoardChannelGainsNamesTheBoardFile) {
  vehicle.set("[gains.yaw]", "k_robustness", "4.0");
  EXPECT_THAT(scenarioError(),
              AllOf(isOneLineNaming(vehiclePath(), "gains.yaw.k_robustness", "unknown key", "allowed here:"),
                    HasSubstr("k_robust")));
}

TEST_F(ScenarioFile, UnknownKeyInAFaultIsRefusedListingTheAllowedKeys) {
  scenario.set("[[faults]]", "rotor", "2");
  EXPECT_THAT(scenarioError(), AllOf(isOneLineNaming(scenarioPath(), "faults[0].rotor", "unknown key", "allowed here:"),
                                     HasSubstr("efficiency"), HasSubstr("time_s")));
}

TEST_F(ScenarioFile, UnknownKeyInADisturbanceIsRefusedListingTheAllowedKeys) {
  scenario.set("[[disturbances]]", "amplitude", "2.0");
  EXPECT_THAT(scenarioError(),
              AllOf(isOneLineNaming(scenarioPath(), "disturbances[0].amplitude", "unknown key", "allowed here:"),
                    HasSubstr("kind"), HasSubstr("channels"), HasSubstr("start_s")));
}

// --- Wrong types ----------------------------------------------------------------------------------------------

TEST_F(ScenarioFile, NumberWrittenAsStringIsRefusedAsWrongType) {
  scenario.set("[scenario]", "duration_s", "\"80\"");
  EXPECT_THAT(scenarioError(),
              AllOf(isOneLineNaming(scenarioPath(), "scenario.duration_s", "\"80\"", "a duration in (0, 1e6] s"),
                    HasSubstr("wrong type")));
}

TEST_F(ScenarioFile, FractionalSubstepCountIsRefusedAsNotAnInteger) {
  scenario.set("[scenario]", "plant_substeps", "2.5");
  EXPECT_THAT(scenarioError(),
              AllOf(isOneLineNaming(scenarioPath(), "scenario.plant_substeps", "2.5", "an integer in [1, 64]"),
                    HasSubstr("wrong type")));
}

TEST_F(ScenarioFile, WholeNumberWrittenAsFloatWhereAnIntegerIsExpectedIsShownAsWritten) {
  // "value 4 has the wrong type (expected an integer ...)" would contradict itself.
  scenario.set("[scenario]", "plant_substeps", "4.0");
  EXPECT_THAT(scenarioError(),
              AllOf(isOneLineNaming(scenarioPath(), "scenario.plant_substeps", "wrong type", "an integer in [1, 64]"),
                    HasSubstr("value 4.0 ")));
}

TEST_F(ScenarioFile, InertiaWithTwoElementsIsRefused) {
  vehicle.set("[vehicle]", "inertia_kg_m2", "[0.082, 0.082]");
  EXPECT_THAT(scenarioError(),
              isOneLineNaming(vehiclePath(), "vehicle.inertia_kg_m2", "value", "an array of 3 numbers"));
}

TEST_F(ScenarioFile, ArrayOfWrongLengthIsReportedWithWhatWasGiven) {
  // "value an array is not allowed (expected an array of 3 numbers ...)" does not say what is wrong with it.
  vehicle.set("[vehicle]", "inertia_kg_m2", "[0.082, 0.082]");
  EXPECT_THAT(scenarioError(), AnyOf(HasSubstr("2 element"), HasSubstr("0.082, 0.082")));
}

TEST_F(ScenarioFile, BooleanWrittenAsStringIsRefusedAsWrongType) {
  scenario.set("[controller]", "widen_initial_funnel", "\"true\"");
  EXPECT_THAT(scenarioError(),
              AllOf(isOneLineNaming(scenarioPath(), "controller.widen_initial_funnel", "\"true\"", "true or false"),
                    HasSubstr("wrong type")));
}

TEST_F(ScenarioFile, TheMeasuredHeadingIsOffUnlessAFileTurnsItOnAndMustBeABoolean) {
  EXPECT_FALSE(loadScenario(writeFiles()).task.controller.measured_heading) << "the paper's tilt about ψ_d";
  vehicle.set("[controller]", "measured_heading", "true");
  EXPECT_TRUE(loadScenario(writeFiles()).task.controller.measured_heading);
  scenario.set("[controller]", "measured_heading", "false");
  EXPECT_FALSE(loadScenario(writeFiles()).task.controller.measured_heading) << "the scenario overrides the vehicle";
  scenario.set("[controller]", "measured_heading", "1");
  EXPECT_THAT(scenarioError(), isOneLineNaming(scenarioPath(), "controller.measured_heading", "1", "true or false"));
}

TEST_F(ScenarioFile, TheVariantsBeyondThePaperAreOffUnlessAFileTurnsThemOn) {
  const control::ControllerConfig paper = loadScenario(writeFiles()).task.controller;
  for (const control::ChannelAdaptation& a : paper.adaptation) {
    EXPECT_EQ(a.bias_rate, 0.0F);
    EXPECT_EQ(a.k_rate, 0.0F);
  }
  EXPECT_FALSE(paper.limits.accel_from_thrust);
  EXPECT_EQ(paper.yaw_rebase_rad, 0.0F);
  scenario.set("[gains.roll]", "bias_rate", "156.25");
  scenario.set("[gains.roll]", "k_rate", "8");
  scenario.set("[gains.roll]", "k_leak", "0.25");
  scenario.set("[limits]", "accel_from_thrust", "true");
  scenario.set("[limits]", "thrust_reserve", "0.2");
  scenario.set("[controller]", "yaw_rebase_rad", "1.0");
  scenario.set("[controller]", "yaw_return_rad_s", "0.05");
  const control::ControllerConfig variant = loadScenario(writeFiles()).task.controller;
  EXPECT_EQ(variant.adaptation[control::kRoll].bias_rate, 156.25F);
  EXPECT_EQ(variant.adaptation[control::kRoll].k_rate, 8.0F);
  EXPECT_EQ(variant.adaptation[control::kRoll].k_leak, 0.25F);
  EXPECT_EQ(variant.adaptation[control::kPitch].bias_rate, 0.0F);
  EXPECT_TRUE(variant.limits.accel_from_thrust);
  EXPECT_EQ(variant.limits.thrust_reserve, 0.2F);
  EXPECT_EQ(variant.yaw_rebase_rad, 1.0F);
  EXPECT_EQ(variant.yaw_return_rad_s, 0.05F);
  scenario.set("[gains.roll]", "bias_rate", "-1");
  EXPECT_THAT(scenarioError(), isOneLineNaming(scenarioPath(), "gains.roll.bias_rate", "-1", ">= 0"));
  scenario.set("[gains.roll]", "bias_rate", "1");
  scenario.set("[limits]", "thrust_reserve", "0.6");
  EXPECT_THAT(scenarioError(), isOneLineNaming(scenarioPath(), "limits.thrust_reserve", "0.6", "too little thrust"));
}

TEST_F(ScenarioFile, TheRobustVariantIsTheRuleOnTheFilesNumbersAndTheScenarioCanTurnItOff) {
  const Scenario paper = loadScenario(writeFiles());
  EXPECT_EQ(paper.variant, control::LawVariant::Paper) << "the paper vehicle says variant = \"paper\"";
  EXPECT_EQ(paper.task.controller.adaptation[control::kZ].bias_rate, 0.0F);
  vehicle.set("[controller]", "variant", "\"robust\"");
  const Scenario robust = loadScenario(writeFiles());
  EXPECT_EQ(robust.variant, control::LawVariant::Robust);
  EXPECT_EQ(robust.vehicle.variant, control::LawVariant::Robust);
  // What flies is control::robustVariant() of the numbers as read; the vehicle keeps the file's own numbers.
  const control::ControllerConfig rule = control::robustVariant(paper.task.controller);
  for (unsigned ch = 0; ch < control::kChannelCount; ++ch) {
    EXPECT_EQ(robust.task.controller.adaptation[ch].bias_rate, rule.adaptation[ch].bias_rate) << ch;
    EXPECT_GT(robust.task.controller.adaptation[ch].bias_rate, 0.0F) << ch;
    EXPECT_EQ(robust.task.controller.gains[ch].k_s, rule.gains[ch].k_s) << ch;
    EXPECT_EQ(robust.vehicle.task.controller.gains[ch].k_s, paper.task.controller.gains[ch].k_s) << ch;
  }
  EXPECT_TRUE(robust.task.controller.measured_heading);
  EXPECT_TRUE(robust.task.controller.limits.accel_from_thrust);
  // A scenario's override of a gain is scaled by the rule like the vehicle's own (roll: k_s × 1.5).
  scenario.set("[gains.roll]", "k_s", "12.0");
  const Scenario roll = loadScenario(writeFiles());
  ASSERT_NE(control::kRobustRule.channels[control::kRoll].k_s_scale, 1.0F);
  EXPECT_EQ(roll.task.controller.gains[control::kRoll].k_s,
            12.0F * control::kRobustRule.channels[control::kRoll].k_s_scale);
  scenario.remove("[gains.roll]", "k_s");
  scenario.set("[controller]", "variant", "\"paper\"");
  const Scenario off = loadScenario(writeFiles());
  EXPECT_EQ(off.variant, control::LawVariant::Paper);
  EXPECT_EQ(off.task.controller.adaptation[control::kZ].bias_rate, 0.0F) << "the scenario flies the paper's law";
  EXPECT_FALSE(off.task.controller.measured_heading);
}

TEST_F(ScenarioFile, AVehicleFileThatDoesNotSayFliesTheRobustVariant) {
  vehicle.remove("[controller]", "variant");
  const Scenario sc = loadScenario(writeFiles());
  EXPECT_EQ(sc.vehicle.variant, control::LawVariant::Robust);
  EXPECT_EQ(sc.variant, control::LawVariant::Robust);
  EXPECT_GT(sc.task.controller.adaptation[control::kZ].bias_rate, 0.0F);
  EXPECT_TRUE(sc.task.controller.limits.accel_from_thrust);
  EXPECT_EQ(loadVehicle(vehiclePath()).variant, control::LawVariant::Robust);
}

TEST_F(ScenarioFile, TheRobustVariantRefusesRatesOfTheFilesOwnAndUnknownNames) {
  vehicle.set("[controller]", "variant", "\"fast\"");
  EXPECT_THAT(boardError(), isOneLineNaming(vehiclePath(), "controller.variant", "\"fast\"", "\"robust\""));
  vehicle.set("[controller]", "variant", "\"robust\"");
  vehicle.set("[gains.yaw]", "bias_rate", "10.0");
  EXPECT_THAT(boardError(), AllOf(isOneLineNaming(vehiclePath(), "controller.variant", "\"robust\"", "paper"),
                                  HasSubstr("gains.yaw.bias_rate")));
  vehicle.set("[gains.yaw]", "bias_rate", "0.0");
  scenario.set("[gains.x]", "k_rate", "2.0");
  EXPECT_THAT(scenarioError(), AllOf(isOneLineNaming(scenarioPath(), "controller.variant", "\"robust\"", "paper"),
                                     HasSubstr("gains.x.k_rate")));
  scenario.remove("[gains.x]", "k_rate");
  // Every other setting the rule sets is refused as well: a value of the file's own would be lost.
  for (const auto& [header, key, value] :
       std::array<std::array<const char*, 3>, 5>{{{"[gains.z]", "k_leak", "0.25"},
                                                  {"[controller]", "measured_heading", "true"},
                                                  {"[controller]", "yaw_rebase_rad", "0.5"},
                                                  {"[limits]", "accel_from_thrust", "true"},
                                                  {"[limits]", "thrust_reserve", "0.4"}}}) {
    scenario.set(header, key, value);
    EXPECT_THAT(scenarioError(), HasSubstr(std::string(header).substr(1, std::string(header).size() - 2) + "." + key))
        << key;
    scenario.remove(header, key);
  }
  EXPECT_NO_THROW((void)loadScenario(writeFiles()));
  // The rule is of the paper's law: another kind flies as configured, its own settings allowed.
  vehicle.set("[controller]", "kind", "\"pid_cascade\"");
  scenario.set("[limits]", "thrust_reserve", "0.4");
  const Scenario pid = loadScenario(writeFiles());
  EXPECT_EQ(pid.task.controller.limits.thrust_reserve, 0.4F);
  EXPECT_EQ(pid.task.controller.adaptation[control::kZ].bias_rate, 0.0F);
}

// --- Non-finite numbers -----------------------------------------------------------------------------------------

TEST_F(ScenarioFile, NanDurationIsRefused) {
  scenario.set("[scenario]", "duration_s", "nan");
  EXPECT_THAT(scenarioError(),
              isOneLineNaming(scenarioPath(), "scenario.duration_s", "value nan", "a duration in (0, 1e6] s"));
}

TEST_F(ScenarioFile, InfiniteGainIsRefused) {
  scenario.set("[gains.x]", "alpha", "inf");
  EXPECT_THAT(scenarioError(), isOneLineNaming(scenarioPath(), "gains.x.alpha", "value inf", "a finite number > 0"));
}

TEST_F(ScenarioFile, InfiniteBoardGainIsRefused) {
  vehicle.set("[gains.roll]", "k_s", "+inf");
  EXPECT_THAT(scenarioError(), isOneLineNaming(vehiclePath(), "gains.roll.k_s", "value inf", "a finite number > 0"));
}

TEST_F(ScenarioFile, MinusInfiniteInitialPositionIsRefused) {
  scenario.set("[initial]", "position_m", "[-inf, 0.0, 0.0]");
  EXPECT_THAT(scenarioError(),
              isOneLineNaming(scenarioPath(), "initial.position_m", "element 0 value -inf", "a finite number"));
}

TEST_F(ScenarioFile, NanInitialVelocityIsRefused) {
  scenario.set("[initial]", "velocity_m_s", "[0.0, 0.0, nan]");
  EXPECT_THAT(scenarioError(),
              isOneLineNaming(scenarioPath(), "initial.velocity_m_s", "element 2 value nan", "a finite number"));
}

// --- Physical values out of range ---------------------------------------------------------------------------

TEST_F(ScenarioFile, NegativeMassIsRefused) {
  vehicle.set("[vehicle]", "mass_kg", "-0.8");
  EXPECT_THAT(scenarioError(), isOneLineNaming(vehiclePath(), "vehicle.mass_kg", "-0.8", "a finite number > 0"));
}

TEST_F(ScenarioFile, NegativeMassOfTheTruePlantIsRefused) {
  scenario.set("[plant]", "mass_kg", "-0.8");
  EXPECT_THAT(scenarioError(), isOneLineNaming(scenarioPath(), "plant.mass_kg", "-0.8", "a finite number > 0"));
}

TEST_F(ScenarioFile, NegativeInertiaElementIsRefused) {
  vehicle.set("[vehicle]", "inertia_kg_m2", "[0.082, -0.5, 0.149]");
  EXPECT_THAT(scenarioError(),
              isOneLineNaming(vehiclePath(), "vehicle.inertia_kg_m2", "element 1 value -0.5", "a finite number > 0"));
}

TEST_F(ScenarioFile, ZeroArmLengthIsRefused) {
  vehicle.set("[vehicle]", "arm_m", "0");
  EXPECT_THAT(scenarioError(), isOneLineNaming(vehiclePath(), "vehicle.arm_m", "value 0 ", "a finite number > 0"));
}

TEST_F(ScenarioFile, NegativeThrustCoefficientIsRefused) {
  vehicle.set("[vehicle]", "thrust_coeff", "-0.5");
  EXPECT_THAT(scenarioError(), isOneLineNaming(vehiclePath(), "vehicle.thrust_coeff", "-0.5", "a finite number > 0"));
}

TEST_F(ScenarioFile, RefusedValueIsShownAsWrittenWithoutBinaryRoundingNoise) {
  // 2e-6 has no exact binary form; printing it with 17 digits gives -1.9999999999999999e-06.
  vehicle.set("[vehicle]", "thrust_coeff", "-2e-6");
  EXPECT_THAT(scenarioError(),
              AllOf(AnyOf(HasSubstr("value -2e-06 "), HasSubstr("value -2e-6 ")), Not(HasSubstr("99999"))));
}

TEST_F(ScenarioFile, ZeroFunnelRateIsRefused) {
  scenario.set("[gains.z]", "rate", "0");
  EXPECT_THAT(scenarioError(), isOneLineNaming(scenarioPath(), "gains.z.rate", "value 0 ", "a finite number > 0"));
}

TEST_F(ScenarioFile, NegativeFunnelRateIsRefused) {
  vehicle.set("[gains.pitch]", "rate", "-3.0");
  EXPECT_THAT(scenarioError(), isOneLineNaming(vehiclePath(), "gains.pitch.rate", "-3", "a finite number > 0"));
}

TEST_F(ScenarioFile, FinalFunnelWidthAboveInitialWidthIsRefused) {
  scenario.set("[gains.x]", "delta_inf", "3.0");  // delta0 = 2 in the vehicle file
  EXPECT_THAT(scenarioError(), isOneLineNaming(scenarioPath(), "gains.x.delta_inf", "3", "<= delta0 = 2"));
}

TEST_F(ScenarioFile, FunnelWidthComparisonShowsTinyWidthsWithoutRoundingThemToZero) {
  // Six decimals would read "value 0.000000 is not allowed (expected <= delta0 = 0.000000)".
  scenario.set("[gains.x]", "delta0", "2e-7").set("[gains.x]", "delta_inf", "3e-7");
  EXPECT_THAT(scenarioError(), AllOf(isOneLineNaming(scenarioPath(), "gains.x.delta_inf", "value", "<= delta0"),
                                     Not(HasSubstr("0.000000"))));
}

TEST_F(ScenarioFile, GammaOfOneIsRefused) {
  scenario.set("[gains.roll]", "gamma", "1.0");
  EXPECT_THAT(scenarioError(), isOneLineNaming(scenarioPath(), "gains.roll.gamma", "value 1 ", "(0, 1)"));
}

TEST_F(ScenarioFile, GammaOfZeroIsRefused) {
  vehicle.set("[gains.yaw]", "gamma", "0.0");
  EXPECT_THAT(scenarioError(), isOneLineNaming(vehiclePath(), "gains.yaw.gamma", "value 0 ", "(0, 1)"));
}

TEST_F(ScenarioFile, FaultEfficiencyAboveOneIsRefused) {
  scenario.set("[[faults]]", "efficiency", "[1.2, 0.80, 0.75, 0.70]");
  EXPECT_THAT(scenarioError(),
              isOneLineNaming(scenarioPath(), "faults[0].efficiency", "element 0 value 1.2", "a number in [0, 1]"));
}

TEST_F(ScenarioFile, NegativeFaultEfficiencyIsRefused) {
  scenario.set("[[faults]]", "efficiency", "[0.85, -0.1, 0.75, 0.70]");
  EXPECT_THAT(scenarioError(),
              isOneLineNaming(scenarioPath(), "faults[0].efficiency", "element 1 value -0.1", "a number in [0, 1]"));
}

TEST_F(ScenarioFile, FaultWithThreeEfficienciesIsRefused) {
  scenario.set("[[faults]]", "efficiency", "[0.85, 0.80, 0.75]");
  EXPECT_THAT(scenarioError(), isOneLineNaming(scenarioPath(), "faults[0].efficiency", "value",
                                               "an array of 4 numbers, each a number in [0, 1]"));
}

TEST_F(ScenarioFile, ZeroEfficiencyEstimateIsRefused) {
  vehicle.set("[rotors]", "efficiency_estimate", "[1.0, 0.0, 1.0, 1.0]");
  EXPECT_THAT(scenarioError(),
              isOneLineNaming(vehiclePath(), "rotors.efficiency_estimate", "element 1 value 0 ", "(0, 1]"));
}

TEST_F(ScenarioFile, MaximumRotorSpeedBelowMinimumIsRefused) {
  vehicle.set("[rotors]", "omega_min_rad_s", "1500.0");  // omega_max_rad_s = 1400
  EXPECT_THAT(scenarioError(),
              isOneLineNaming(vehiclePath(), "rotors.omega_max_rad_s", "1400", "> omega_min_rad_s = 1500"));
}

TEST_F(ScenarioFile, MaximumRotorSpeedEqualToMinimumIsRefused) {
  vehicle.set("[rotors]", "omega_min_rad_s", "1400.0");
  EXPECT_THAT(scenarioError(),
              isOneLineNaming(vehiclePath(), "rotors.omega_max_rad_s", "1400", "> omega_min_rad_s = 1400"));
}

TEST_F(ScenarioFile, TruePlantRotorRangeBelowItsMinimumIsRefused) {
  scenario.set("[plant]", "omega_max_rad_s", "100.0").set("[plant]", "omega_min_rad_s", "200.0");
  EXPECT_THAT(scenarioError(),
              isOneLineNaming(scenarioPath(), "plant.omega_max_rad_s", "100", "> omega_min_rad_s = 200"));
}

TEST_F(ScenarioFile, ZeroDurationIsRefused) {
  scenario.set("[scenario]", "duration_s", "0.0");
  EXPECT_THAT(scenarioError(),
              isOneLineNaming(scenarioPath(), "scenario.duration_s", "value 0 ", "a duration in (0, 1e6] s"));
}

TEST_F(ScenarioFile, RotorRangeThatCannotLiftTheVehicleIsRefused) {
  // 4 b Ω² = 4 · 2e-6 · 300² = 0.72 N against m g = 0.8 · 9.81 = 7.85 N.
  vehicle.set("[rotors]", "omega_max_rad_s", "300.0");
  EXPECT_THAT(scenarioError(),
              AllOf(isOneLineNaming(vehiclePath(), "rotors.omega_max_rad_s", "300", "cannot lift the vehicle"),
                    HasSubstr("m·g")));
}

TEST_F(ScenarioFile, LiftShortfallShowsTheThrustWithoutRoundingItToZero) {
  // 4 b Ω² = 4 · 2e-6 · 0.1² = 8e-8 N; six decimals would show it as 0.000000 N.
  vehicle.set("[rotors]", "omega_max_rad_s", "0.1");
  EXPECT_THAT(scenarioError(),
              AllOf(isOneLineNaming(vehiclePath(), "rotors.omega_max_rad_s", "0.1", "cannot lift the vehicle"),
                    Not(HasSubstr("= 0.000000 N"))));
}

TEST_F(ScenarioFile, TruePlantTooHeavyForItsRotorsIsRefused) {
  // 4 b Ω² = 15.7 N against m g = 20 · 9.81 = 196 N.
  scenario.set("[plant]", "mass_kg", "20.0");
  EXPECT_THAT(scenarioError(),
              isOneLineNaming(scenarioPath(), "plant.omega_max_rad_s", "1400", "cannot lift the vehicle"));
}

// --- Names that are not in the list ------------------------------------------------------------------------------

TEST_F(ScenarioFile, UnknownSwitchingNameIsRefused) {
  scenario.set("[controller]", "switching", "\"smooth\"");
  EXPECT_THAT(scenarioError(), isOneLineNaming(scenarioPath(), "controller.switching", "\"smooth\"",
                                               "one of \"sign\", \"sat\", \"tanh\""));
}

TEST_F(ScenarioFile, UnknownSwitchingNameOnTheBoardIsRefused) {
  vehicle.set("[controller]", "switching", "\"Sign\"");
  EXPECT_THAT(scenarioError(),
              isOneLineNaming(vehiclePath(), "controller.switching", "\"Sign\"", "one of \"sign\", \"sat\", \"tanh\""));
}

TEST_F(ScenarioFile, UnknownDisturbanceKindIsRefused) {
  scenario.set("[[disturbances]]", "kind", "\"gust\"");
  EXPECT_THAT(scenarioError(), isOneLineNaming(scenarioPath(), "disturbances[0].kind", "\"gust\"",
                                               "one of \"paper\", \"constant\", \"sine\""));
}

TEST_F(ScenarioFile, UnknownDisturbanceChannelIsRefused) {
  scenario.set("[[disturbances]]", "channels", "[\"roll\", \"thrust\"]");
  EXPECT_THAT(scenarioError(), isOneLineNaming(scenarioPath(), "disturbances[0].channels", "\"thrust\"",
                                               "each one of \"x\", \"y\", \"z\", \"roll\", \"pitch\", \"yaw\""));
}

// --- Control rates ------------------------------------------------------------------------------------------

TEST_F(ScenarioFile, ControlRateBelowTheMinimumIsRefused) {
  scenario.set("[controller]", "control_rate_hz", "100");
  EXPECT_THAT(scenarioError(),
              isOneLineNaming(scenarioPath(), "controller.control_rate_hz", "value 100 ", "[250, 8000]"));
}

TEST_F(ScenarioFile, ControlRateWhosePeriodIsNotWholeMicrosecondsIsRefused) {
  scenario.set("[controller]", "control_rate_hz", "999");
  EXPECT_THAT(scenarioError(), isOneLineNaming(scenarioPath(), "controller.control_rate_hz", "value 999 ",
                                               "whole number of microseconds"));
}

TEST_F(ScenarioFile, BoardControlRateWhosePeriodIsNotWholeMicrosecondsIsRefused) {
  vehicle.set("[controller]", "control_rate_hz", "999");
  EXPECT_THAT(scenarioError(), isOneLineNaming(vehiclePath(), "controller.control_rate_hz", "value 999 ",
                                               "whole number of microseconds"));
}

TEST_F(ScenarioFile, ControlRateAboveTheMaximumIsRefused) {
  scenario.set("[controller]", "control_rate_hz", "9000");
  EXPECT_THAT(scenarioError(),
              isOneLineNaming(scenarioPath(), "controller.control_rate_hz", "value 9000 ", "[250, 8000]"));
}

// --- Files that are missing, unreadable or not TOML --------------------------------------------------------------

TEST_F(ScenarioFile, MissingBoardFileIsRefusedNamingThePathTried) {
  scenario.set("[scenario]", "vehicle", "\"no_such_vehicle.toml\"");
  EXPECT_THAT(scenarioError(),
              AllOf(isOneLineNaming(scenarioPath(), "scenario.vehicle", "\"no_such_vehicle.toml\"", "a vehicle file"),
                    HasSubstr((dir / "no_such_vehicle.toml").string()), HasSubstr("does not exist")));
}

TEST_F(ScenarioFile, MissingScenarioFileIsRefusedNamingIt) {
  const std::filesystem::path absent = dir / "absent.toml";
  EXPECT_THAT(configErrorOf([&] { (void)loadScenario(absent); }),
              AllOf(Not(HasSubstr("\n")), StartsWith(absent.string() + ":"), HasSubstr("cannot read")));
}

TEST_F(ScenarioFile, MissingBoardFileGivenDirectlyIsRefusedNamingIt) {
  const std::filesystem::path absent = dir / "absent_vehicle.toml";
  EXPECT_THAT(configErrorOf([&] { (void)loadVehicle(absent); }),
              AllOf(Not(HasSubstr("\n")), StartsWith(absent.string() + ":"), HasSubstr("cannot read")));
}

TEST_F(ScenarioFile, ScenarioPathThatIsAFolderIsReportedAsUnreadable) {
  // Reading a folder must not look like an empty file ("field 'scenario': missing").
  const std::filesystem::path folder = dir / "a_folder.toml";
  std::filesystem::create_directory(folder);
  EXPECT_THAT(configErrorOf([&] { (void)loadScenario(folder); }),
              AllOf(Not(HasSubstr("\n")), StartsWith(folder.string() + ":"), Not(HasSubstr("missing")),
                    AnyOf(HasSubstr("cannot read"), HasSubstr("directory"), HasSubstr("folder"))));
}

TEST_F(ScenarioFile, MalformedScenarioIsRefusedWithLineAndColumn) {
  writeFiles();
  test::writeText(scenarioPath(), "[scenario]\nname = \"broken\"\nduration_s = = 3.0\n");
  EXPECT_THAT(configErrorOf([&] { (void)loadScenario(scenarioPath()); }),
              AllOf(Not(HasSubstr("\n")), StartsWith(scenarioPath().string() + ":3:"),
                    ContainsRegex(":3:[0-9]+: not valid TOML")));
}

TEST_F(ScenarioFile, MalformedBoardIsRefusedWithItsPathLineAndColumn) {
  vehicle.append("[vehicle");  // unterminated header on the last line
  const std::string message = scenarioError();
  EXPECT_THAT(message,
              AllOf(Not(HasSubstr("\n")), StartsWith(vehiclePath().string() + ":"), HasSubstr("not valid TOML")));
  EXPECT_THAT(message, ContainsRegex(":[0-9]+:[0-9]+: not valid TOML"));
}

TEST_F(ScenarioFile, DuplicateKeyIsRefusedAsInvalidToml) {
  scenario.append("[gains.x]\nalpha = 1.0\nalpha = 2.0");
  EXPECT_THAT(scenarioError(),
              AllOf(Not(HasSubstr("\n")), StartsWith(scenarioPath().string() + ":"), HasSubstr("not valid TOML")));
}

// --- Text that would break the line -------------------------------------------------------------------------------

TEST_F(ScenarioFile, KeyContainingALineBreakIsReportedOnOneLine) {
  scenario.set("", R"("bad\nkey")", "1");
  EXPECT_THAT(scenarioError(),
              AllOf(Not(HasSubstr("\n")), StartsWith(scenarioPath().string() + ":"), HasSubstr("unknown key")));
}

TEST_F(ScenarioFile, StringValueContainingALineBreakIsReportedOnOneLine) {
  scenario.set("[controller]", "switching", R"("sa\nt")");
  EXPECT_THAT(scenarioError(), AllOf(Not(HasSubstr("\n")), StartsWith(scenarioPath().string() + ":"),
                                     HasSubstr("controller.switching")));
}

}  // namespace
}  // namespace funnelfc::sim

// --- Controller kinds ---------------------------------------------------------------------------------------------

namespace funnelfc::sim {
namespace {

TEST_F(ScenarioFile, TheVehicleFlysThePapersLawUnlessAFileNamesAnotherKind) {
  EXPECT_EQ(loadScenario(writeFiles()).task.controller.kind, control::ControllerKind::PpcNftsmc);
  scenario.set("[controller]", "kind", "\"pid_cascade\"");
  EXPECT_EQ(loadScenario(writeFiles()).task.controller.kind, control::ControllerKind::PidCascade);
  scenario.set("[controller]", "kind", "\"nftsmc\"");
  EXPECT_EQ(loadScenario(writeFiles()).task.controller.kind, control::ControllerKind::Nftsmc);
}

TEST_F(ScenarioFile, AnUnknownControllerKindIsRefusedListingTheKinds) {
  scenario.set("[controller]", "kind", "\"lqr\"");
  EXPECT_THAT(scenarioError(), AllOf(isOneLineNaming(scenarioPath(), "controller.kind", "\"lqr\"", "\"ppc_nftsmc\""),
                                     HasSubstr("\"nftsmc\""), HasSubstr("\"pid_cascade\"")));
}

TEST_F(ScenarioFile, TheCascadeStartsFromPx4sDefaultsForThisVehicleAndAFileOverridesAGain) {
  // GIVEN the vehicle file without its tuned [pid_cascade] gains
  for (const char* key : {"torque_scale_nm", "xy_p", "xy_vel_p", "xy_vel_i", "z_p", "z_vel_p", "z_vel_i", "roll_p",
                          "pitch_p", "yaw_p", "rate_p", "rate_i"}) {
    vehicle.remove("[pid_cascade]", key);
  }
  const Scenario defaults = loadScenario(writeFiles());
  const control::ControllerConfig& c = defaults.task.controller;
  const control::PidCascadeGains px4 = control::px4DefaultGains(c.vehicle, c.limits);
  // THEN the cascade has PX4's gains, its torque scale the vehicle's torque limits
  EXPECT_FLOAT_EQ(c.pid.xy_vel_p, 1.8F);
  EXPECT_EQ(c.pid.torque_scale_nm, c.limits.torque_max);
  EXPECT_EQ(c.pid.torque_scale_nm, px4.torque_scale_nm);
  // AND a key of the vehicle file or of the scenario overrides one gain, the others keep theirs
  vehicle.set("[pid_cascade]", "rate_p", "[0.3, 0.3, 0.4]");
  scenario.set("[pid_cascade]", "xy_p", "1.5");
  const Scenario tuned = loadScenario(writeFiles());
  EXPECT_FLOAT_EQ(tuned.task.controller.pid.xy_p, 1.5F);
  EXPECT_FLOAT_EQ(tuned.task.controller.pid.rate_p[2], 0.4F);
  EXPECT_FLOAT_EQ(tuned.task.controller.pid.z_p, px4.z_p);
}

TEST_F(ScenarioFile, TheRepositorysVehicleFliesItsTunedCascadeGains) {
  const control::PidCascadeGains& g = loadScenario(writeFiles()).task.controller.pid;
  EXPECT_FLOAT_EQ(g.torque_scale_nm[0], 48.6F);
  EXPECT_FLOAT_EQ(g.z_vel_p, 40.5F);
  EXPECT_FLOAT_EQ(g.rate_i[2], 0.8F);
  EXPECT_FLOAT_EQ(g.xy_vel_d, 0.0592593F);
  EXPECT_FLOAT_EQ(g.rate_max_deg_s[0], 220.0F);  // not tuned: PX4's
}

TEST_F(ScenarioFile, BadCascadeGainsAreRefusedWithOneLine) {
  scenario.set("[pid_cascade]", "yaw_weight", "1.5");
  EXPECT_THAT(scenarioError(), isOneLineNaming(scenarioPath(), "pid_cascade.yaw_weight", "1.5", "(0, 1]"));
  scenario.set("[pid_cascade]", "yaw_weight", "0.4");
  scenario.set("[pid_cascade]", "rate_i", "[0.2, nan, 0.1]");
  EXPECT_THAT(scenarioError(), isOneLineNaming(scenarioPath(), "pid_cascade.rate_i", "nan", ">= 0"));
  scenario.set("[pid_cascade]", "rate_i", "[0.2, 0.2, 0.1]");
  scenario.set("[pid_cascade]", "rate_gain", "1.0");
  EXPECT_THAT(scenarioError(), isOneLineNaming(scenarioPath(), "pid_cascade.rate_gain", "unknown key", "rate_p"));
}

}  // namespace
}  // namespace funnelfc::sim
