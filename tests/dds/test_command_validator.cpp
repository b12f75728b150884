// CommandValidator: every rule of a ground command, without DDS. A rejected command changes nothing but the
// rejection count, the last rejected sequence and the reason.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "funnelfc/ground/command_validator.hpp"

namespace funnelfc::ground {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

CommandRequest request(std::uint32_t sequence, CommandKind kind) {
  CommandRequest r;
  r.sequence = sequence;
  r.kind = static_cast<std::uint32_t>(kind);
  return r;
}

CommandRequest setpoint(std::uint32_t sequence, float x, float y, float z, float yaw) {
  CommandRequest r = request(sequence, CommandKind::SetSetpoint);
  r.position_m = {x, y, z};
  r.yaw_rad = yaw;
  return r;
}

/// What a rejection must leave untouched.
struct Observable {
  ControlState view;
  std::uint32_t accepted;
  std::uint32_t last_accepted;
  friend bool operator==(const Observable&, const Observable&) = default;
};
Observable observe(const CommandValidator& v) { return {v.view(), v.acceptedCount(), v.lastAcceptedSequence()}; }

/// A validator whose view is @p state, with @p accepted commands accepted so far.
CommandValidator inState(ControlState state) {
  CommandValidator v;
  v.syncVehicle(state, 0);
  return v;
}

class CommandValidatorWithFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = std::filesystem::temp_directory_path() / ("funnelfc_validator_" + std::to_string(getpid()) + "_" +
                                                    ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir);
    file = dir / "paper.toml";
    std::ofstream(file) << "[scenario]\n";
  }
  void TearDown() override { std::filesystem::remove_all(dir); }
  std::filesystem::path dir;
  std::filesystem::path file;
};

TEST(CommandValidator, AcceptsArmWhenDisarmedAndSeesTheVehicleArmed) {
  CommandValidator v;
  const auto verdict = v.process(request(1, CommandKind::Arm));
  ASSERT_TRUE(verdict.accepted) << verdict.reason;
  EXPECT_EQ(verdict.command.kind, CommandKind::Arm);
  EXPECT_EQ(verdict.command.sequence, 1U);
  EXPECT_EQ(v.view().mode, hal::TaskMode::Armed);
  EXPECT_EQ(v.acceptedCount(), 1U);
  EXPECT_EQ(v.lastAcceptedSequence(), 1U);
  EXPECT_EQ(v.rejectedCount(), 0U);
}

TEST(CommandValidator, ArmThenStartAtOnceIsJudgedAsTheVehicleWillSeeIt) {
  CommandValidator v;
  ASSERT_TRUE(v.process(request(1, CommandKind::Arm)).accepted);
  // The vehicle has not carried ARM out yet: its report still says disarmed.
  v.syncVehicle(ControlState{hal::TaskMode::Disarmed, false}, 0);
  const auto start = v.process(request(2, CommandKind::Start));
  EXPECT_TRUE(start.accepted) << start.reason;
  EXPECT_TRUE(v.view().running);
}

TEST(CommandValidator, FollowsTheVehicleOnceEveryAcceptedCommandIsApplied) {
  CommandValidator v;
  ASSERT_TRUE(v.process(request(1, CommandKind::Arm)).accepted);
  // The vehicle carried ARM out, and its arm() failed (say, an implausible sample): it stays disarmed.
  v.syncVehicle(ControlState{hal::TaskMode::Disarmed, false}, 1);
  EXPECT_EQ(v.view().mode, hal::TaskMode::Disarmed);
  EXPECT_FALSE(v.process(request(2, CommandKind::Start)).accepted);
}

TEST(CommandValidator, RejectsKindsOutsideTheEnumeration) {
  for (const std::uint32_t kind : {6U, 7U, 255U, 1000U, std::numeric_limits<std::uint32_t>::max()}) {
    CommandValidator v;
    CommandRequest r;
    r.sequence = 1;
    r.kind = kind;
    const auto verdict = v.process(r);
    EXPECT_FALSE(verdict.accepted) << kind;
    EXPECT_THAT(verdict.reason, HasSubstr("kind: value " + std::to_string(kind) + " is not allowed")) << kind;
    EXPECT_THAT(verdict.reason, HasSubstr("expected ARM, DISARM, START, STOP, SET_SCENARIO or SET_SETPOINT"));
  }
}

TEST(CommandValidator, RejectsSequenceZeroRepeatedAndOlderNumbers) {
  CommandValidator v;
  EXPECT_FALSE(v.process(request(0, CommandKind::Disarm)).accepted);
  ASSERT_TRUE(v.process(request(5, CommandKind::Disarm)).accepted);
  const auto repeated = v.process(request(5, CommandKind::Disarm));
  EXPECT_FALSE(repeated.accepted);
  EXPECT_THAT(repeated.reason, HasSubstr("sequence_number: value 5 is not allowed (expected > 5, the last accepted)"));
  EXPECT_FALSE(v.process(request(4, CommandKind::Disarm)).accepted);
  EXPECT_TRUE(v.process(request(6, CommandKind::Disarm)).accepted);
  EXPECT_EQ(v.rejectedCount(), 3U);
}

TEST(CommandValidator, ARejectedCommandDoesNotUseUpItsSequenceNumber) {
  CommandValidator v;
  EXPECT_FALSE(v.process(request(1, CommandKind::Start)).accepted);  // disarmed
  EXPECT_TRUE(v.process(request(1, CommandKind::Arm)).accepted);
}

TEST(CommandValidator, RejectsNonFiniteAndOutOfRangeSetpoints) {
  struct Case {
    float x, y, z, yaw;
    const char* field;
  };
  const std::vector<Case> cases = {
      {kNaN, 0, 1, 0, "position_m[0]: value nan"},
      {kInf, 0, 1, 0, "position_m[0]: value inf"},
      {-kInf, 0, 1, 0, "position_m[0]: value -inf"},
      {100.01F, 0, 1, 0, "position_m[0]: value 100.01"},
      {-100.01F, 0, 1, 0, "position_m[0]: value -100.01"},
      {0, kNaN, 1, 0, "position_m[1]: value nan"},
      {0, 1e30F, 1, 0, "position_m[1]: value 1e+30"},
      {0, -101, 1, 0, "position_m[1]: value -101"},
      {0, 0, kNaN, 0, "position_m[2]: value nan"},
      {0, 0, -0.01F, 0, "position_m[2]: value -0.01"},
      {0, 0, 100.5F, 0, "position_m[2]: value 100.5"},
      {0, 0, -kInf, 0, "position_m[2]: value -inf"},
      {0, 0, 1, kNaN, "yaw_rad: value nan"},
      {0, 0, 1, 3.2F, "yaw_rad: value 3.2"},
      {0, 0, 1, -3.2F, "yaw_rad: value -3.2"},
      {0, 0, 1, kInf, "yaw_rad: value inf"},
  };
  for (const Case& c : cases) {
    CommandValidator v = inState({hal::TaskMode::Armed, true});
    const Observable before = observe(v);
    const auto verdict = v.process(setpoint(1, c.x, c.y, c.z, c.yaw));
    EXPECT_FALSE(verdict.accepted) << c.field;
    EXPECT_THAT(verdict.reason, HasSubstr(c.field));
    EXPECT_THAT(verdict.reason, HasSubstr("is not allowed (expected a finite number in ["));
    EXPECT_EQ(observe(v), before) << c.field;
  }
}

TEST(CommandValidator, AcceptsSetpointsOnTheBoundsAndCopiesThem) {
  const CommandLimits limits;
  const std::vector<std::array<float, 4>> cases = {
      {100, -100, 0, limits.max_yaw_rad}, {-100, 100, 100, -limits.max_yaw_rad}, {0, 0, 0, 0}, {1.5F, -2.5F, 3, 0.5F}};
  for (const auto& c : cases) {
    CommandValidator v = inState({hal::TaskMode::Armed, false});
    const auto verdict = v.process(setpoint(1, c[0], c[1], c[2], c[3]));
    ASSERT_TRUE(verdict.accepted) << verdict.reason;
    EXPECT_EQ(verdict.command.position_m, (std::array<float, 3>{c[0], c[1], c[2]}));
    EXPECT_EQ(verdict.command.yaw_rad, c[3]);
  }
}

TEST(CommandValidator, LimitsAreConfigurable) {
  CommandValidator v(
      CommandLimits{.max_horizontal_m = 5, .min_altitude_m = 0.5F, .max_altitude_m = 10, .max_yaw_rad = 1});
  v.syncVehicle({hal::TaskMode::Armed, false}, 0);
  EXPECT_FALSE(v.process(setpoint(1, 6, 0, 1, 0)).accepted);
  EXPECT_FALSE(v.process(setpoint(1, 0, 0, 0.4F, 0)).accepted);
  EXPECT_FALSE(v.process(setpoint(1, 0, 0, 1, 1.5F)).accepted);
  EXPECT_TRUE(v.process(setpoint(1, 5, -5, 10, -1)).accepted);
}

TEST_F(CommandValidatorWithFile, AcceptsAnExistingScenarioFileWhenDisarmed) {
  CommandValidator v;
  CommandRequest r = request(1, CommandKind::SetScenario);
  r.scenario_path = file.string();
  const auto verdict = v.process(r);
  ASSERT_TRUE(verdict.accepted) << verdict.reason;
  EXPECT_EQ(verdict.command.scenarioPath(), file.string());
}

TEST_F(CommandValidatorWithFile, RejectsEmptyMissingDirectoryControlCharacterAndOverlongPaths) {
  struct Case {
    std::string path;
    std::string why;
  };
  const std::vector<Case> cases = {
      {"", "expected the path of an existing scenario file"},
      {(dir / "missing.toml").string(), "no such file on the vehicle's host"},
      {dir.string(), "not a regular file"},
      {file.string() + "\n", "value \"" + file.string() + "\\n\" is not allowed (expected no control characters)"},
      {std::string(256, 'a'), "a value of 256 characters is not allowed (expected at most 255)"},
  };
  for (const Case& c : cases) {
    CommandValidator v;
    CommandRequest r = request(1, CommandKind::SetScenario);
    r.scenario_path = c.path;
    const auto verdict = v.process(r);
    EXPECT_FALSE(verdict.accepted) << c.why;
    EXPECT_THAT(verdict.reason, HasSubstr("scenario_path"));
    EXPECT_THAT(verdict.reason, HasSubstr(c.why));
    EXPECT_THAT(verdict.reason, Not(HasSubstr("\n")));
  }
}

TEST_F(CommandValidatorWithFile, EveryKindIsAllowedExactlyInTheDocumentedStates) {
  const ControlState disarmed{hal::TaskMode::Disarmed, false};
  const ControlState armed{hal::TaskMode::Armed, false};
  const ControlState running{hal::TaskMode::Armed, true};
  const ControlState failsafe{hal::TaskMode::Failsafe, false};
  const ControlState failsafe_running{hal::TaskMode::Failsafe, true};
  const std::vector<ControlState> states = {disarmed, armed, running, failsafe, failsafe_running};
  struct Rule {
    CommandKind kind;
    std::vector<bool> allowed;  // per state above
  };
  const std::vector<Rule> rules = {
      {CommandKind::Arm, {true, false, false, false, false}},
      {CommandKind::Disarm, {true, true, true, true, true}},
      {CommandKind::Start, {false, true, false, false, false}},
      {CommandKind::Stop, {false, false, true, false, true}},
      {CommandKind::SetSetpoint, {false, true, true, false, false}},
      {CommandKind::SetScenario, {true, false, false, false, false}},
  };
  for (const Rule& rule : rules) {
    for (std::size_t s = 0; s < states.size(); ++s) {
      CommandValidator v = inState(states[s]);
      CommandRequest r = request(1, rule.kind);
      r.position_m = {0, 0, 1};
      r.scenario_path = file.string();
      const Observable before = observe(v);
      const auto verdict = v.process(r);
      EXPECT_EQ(verdict.accepted, rule.allowed[s])
          << commandKindName(rule.kind) << " in state " << s << ": " << verdict.reason;
      if (!verdict.accepted) {
        EXPECT_THAT(verdict.reason, HasSubstr("not allowed while"));
        EXPECT_EQ(observe(v), before);
      }
    }
  }
}

TEST(CommandValidator, ArmInFailsafeSaysToDisarmFirst) {
  CommandValidator v = inState({hal::TaskMode::Failsafe, false});
  const auto arm = v.process(request(1, CommandKind::Arm));
  EXPECT_FALSE(arm.accepted);
  EXPECT_EQ(arm.reason,
            "command 1 (ARM): not allowed while in failsafe (ARM needs the vehicle disarmed; leaving failsafe takes "
            "DISARM first)");
  EXPECT_TRUE(v.process(request(1, CommandKind::Disarm)).accepted);
  EXPECT_TRUE(v.process(request(2, CommandKind::Arm)).accepted);
}

TEST(CommandValidator, ARejectedCommandChangesNothingButTheRejectionRecord) {
  CommandValidator v;
  ASSERT_TRUE(v.process(request(1, CommandKind::Arm)).accepted);
  ASSERT_TRUE(v.process(request(2, CommandKind::Start)).accepted);
  const Observable before = observe(v);
  std::vector<CommandRequest> bad = {request(2, CommandKind::Stop),          // old sequence
                                     request(3, CommandKind::Arm),           // already armed
                                     request(3, CommandKind::Start),         // already running
                                     setpoint(3, kNaN, 0, 1, 0),             // not finite
                                     request(3, CommandKind::SetScenario)};  // empty path
  CommandRequest unknown;
  unknown.sequence = 3;
  unknown.kind = 42;
  bad.push_back(unknown);
  std::uint32_t rejected = 0;
  for (const CommandRequest& r : bad) {
    const auto verdict = v.process(r);
    EXPECT_FALSE(verdict.accepted);
    ++rejected;
    EXPECT_EQ(observe(v), before);
    EXPECT_EQ(v.rejectedCount(), rejected);
    EXPECT_EQ(v.lastRejectedSequence(), r.sequence);
    EXPECT_EQ(v.lastRejectionReason(), verdict.reason);
  }
}

TEST(CommandValidator, ReasonsNameTheCommandAndStayOneLineOfAtMost255Characters) {
  CommandValidator v;
  const auto start = v.process(request(7, CommandKind::Start));
  EXPECT_EQ(start.reason,
            "command 7 (START): not allowed while disarmed (START needs the vehicle armed and not running)");
  v.reject(8, std::string(400, 'x'));
  EXPECT_EQ(v.lastRejectionReason().size(), kMaxReasonChars);
}

TEST(CommandValidator, EvaluateAloneChangesNothing) {
  CommandValidator v;
  const auto verdict = v.evaluate(request(1, CommandKind::Arm));
  EXPECT_TRUE(verdict.accepted);
  EXPECT_EQ(v.acceptedCount(), 0U);
  EXPECT_EQ(v.lastAcceptedSequence(), 0U);
  EXPECT_EQ(v.view().mode, hal::TaskMode::Disarmed);
}

}  // namespace
}  // namespace funnelfc::ground
