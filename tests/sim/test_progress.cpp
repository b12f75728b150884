// The tools' progress line (sim_host/apps/progress.hpp): what it says (done, rate, time left), and that it stays
// silent when standard error is not a terminal (ctest's case) or with --quiet: funnel-sim and funnel-replay then
// write no carriage return.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "../../sim_host/apps/progress.hpp"
#include "../common/cli_tool.hpp"
#include "scenario_files.hpp"

namespace funnelfc::test {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

TEST(ProgressLine, SaysDoneTotalRateAndTimeLeft) {
  const std::string text = apps::progressText(20.0, 80.0, 0.1, "s", "x real time");
  EXPECT_THAT(text, HasSubstr("20 / 80 s (25 %)"));
  EXPECT_THAT(text, HasSubstr("200 x real time"));
  EXPECT_THAT(text, HasSubstr("about 0 s left"));
  EXPECT_THAT(apps::progressText(300.0, 8000.0, 10.0, "rows", "runs/s"), HasSubstr("30 runs/s, about 4 min 17 s left"));
  // done: no time left; nothing done yet or no time passed: no rate (no division by zero)
  EXPECT_THAT(apps::progressText(80.0, 80.0, 2.0, "s", "x"), Not(HasSubstr("left")));
  EXPECT_EQ(apps::progressText(0.0, 80.0, 0.0, "s", "x"), "  0 / 80 s (0 %)");
  EXPECT_EQ(apps::progressText(0.0, 0.0, 1.0, "rows", "runs/s"), "  0 / 0 rows (100 %)");
  EXPECT_EQ(apps::shortDuration(7325.0), "2 h 2 min");
}

TEST(ProgressLine, IsSilentWhenStandardErrorIsNotATerminalOrQuiet) {
  // ctest runs the tests with standard error on a pipe or a file
  const apps::ProgressLine line(true, "s", "x");
  EXPECT_FALSE(line.shown());
  const apps::ProgressLine quiet(false, "s", "x");
  EXPECT_FALSE(quiet.shown());
  TempDir dir;
  const CliResult r = runTool(FUNNEL_SIM_EXE, {"--scenario", kPaperScenario.string(), "--duration", "5"}, dir.path());
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err.find('\r'), std::string::npos);
  EXPECT_EQ(r.out.find('\r'), std::string::npos);
}

}  // namespace
}  // namespace funnelfc::test
