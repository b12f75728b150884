#pragma once
/// @file
/// A campaign's results: one row per (run, controller), as runs.csv and the shard files write it, and the
/// summary over the rows (summary.json).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "funnelfc/sim/campaign/campaign.hpp"
#include "funnelfc/sim/metrics.hpp"

namespace funnelfc::sim::campaign {

/// One (run, controller) of a campaign.
struct Row {
  std::uint64_t run = 0;
  std::string controller;
  std::uint64_t seed = 0;
  bool ok = true;                  ///< status "ok"; false: "failed" (the scenario or the run refused to start)
  std::string reason;              ///< failed: the one-line reason
  std::vector<std::string> draws;  ///< the drawn values, one cell per draw column
  bool feasible = false;
  std::string infeasible_reason;
  // The metrics (ok rows; NaN where not defined, an empty cell in runs.csv).
  bool contained = false;
  double max_funnel_ratio = RunMetrics::kNone;
  std::uint64_t funnel_events = 0;
  double post_fault_rms_m = RunMetrics::kNone;
  double position_max_error_after_fault_m = RunMetrics::kNone;
  double recovery_time_s = RunMetrics::kNone;  ///< NaN: never recovered
  double chattering = RunMetrics::kNone;       ///< Σ torque IADU [N·m]
  double saturated_time_s = RunMetrics::kNone;
  bool failsafe = false;
  bool lost = false;  ///< the vehicle lost (lostVehicle())
  std::uint64_t control_output_hash = 0;
};

/// The metrics of a run into @p row: contained = complete, no failsafe, no non-finite step, no funnel event;
/// lost as lostVehicle() with @p lost_rms_m.
void fillMetrics(Row& row, const RunMetrics& m, double lost_rms_m);

/// Whether an ok row lost the vehicle: it failed safe (the motors stopped in flight: the metrics stop at the first
/// failsafe step, so its post-fault RMS covers only what was flown before), or its post-fault RMS is above
/// @p lost_rms_m or not defined (the run never reached the window).
[[nodiscard]] bool lostVehicle(bool failsafe, double post_fault_rms_m, double lost_rms_m);

/// runs.csv's header for a campaign whose draw columns are @p draw_columns.
[[nodiscard]] std::string csvHeader(const std::vector<std::string>& draw_columns);
/// One row as a CSV line, without the line break (cells with a comma, a quote or a line break are quoted).
[[nodiscard]] std::string csvLine(const Row& row);
/// Parses a line that csvLine() wrote, with @p draw_count draw cells; nullopt when it is not one.
[[nodiscard]] std::optional<Row> parseCsvLine(const std::string& line, std::size_t draw_count);

/// The rows of a shard file: its header must be @p header; a last line without its line break (a writer killed
/// mid-line) is left out and @p torn set. Throws ConfigError naming the file and line otherwise.
[[nodiscard]] std::vector<Row> readShardFile(const std::filesystem::path& file, const std::string& header,
                                             std::size_t draw_count, bool* torn = nullptr);

/// Rows sorted by run, then by the order of @p controllers.
void sortRows(std::vector<Row>& rows, const std::vector<std::string>& controllers);

/// The command that re-flies one run alone with its recordings.
[[nodiscard]] std::string reflyCommand(const std::string& campaign_arg, std::uint64_t run,
                                       const std::string& controller);

/// summary.json over @p rows (every row of the campaign): per controller the containment rate with its
/// Clopper–Pearson 95 % interval and nearest-rank percentiles, over all runs and over the feasible ones.
[[nodiscard]] nlohmann::json summarize(const Campaign& campaign, const std::vector<Row>& rows,
                                       const std::string& campaign_arg);

}  // namespace funnelfc::sim::campaign
