#include "funnelfc/sim/campaign/results.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "funnelfc/sim/campaign/statistics.hpp"
#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/task/task_config.hpp"

namespace funnelfc::sim::campaign {
namespace {

constexpr std::array<const char*, 5> kLeadColumns = {"run", "controller", "seed", "status", "reason"};
constexpr std::array<const char*, 13> kTailColumns = {"feasible",
                                                      "infeasible_reason",
                                                      "contained",
                                                      "max_funnel_ratio",
                                                      "funnel_events",
                                                      "post_fault_rms_m",
                                                      "position_max_error_after_fault_m",
                                                      "recovery_time_s",
                                                      "chattering",
                                                      "saturated_time_s",
                                                      "failsafe",
                                                      "lost",
                                                      "control_output_hash"};

std::string quoted(const std::string& cell) {
  if (cell.find_first_of(",\"\n\r") == std::string::npos) {
    return cell;
  }
  std::string q = "\"";
  for (const char c : cell) {
    q += c == '"' ? "\"\"" : std::string(1, c);
  }
  return q + "\"";
}

/// The cells of a CSV line; nullopt when a quote is not closed.
std::optional<std::vector<std::string>> splitCsv(const std::string& line) {
  std::vector<std::string> cells(1);
  bool in_quotes = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (in_quotes) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cells.back() += '"';
        ++i;
      } else if (c == '"') {
        in_quotes = false;
      } else {
        cells.back() += c;
      }
    } else if (c == '"') {
      in_quotes = true;
    } else if (c == ',') {
      cells.emplace_back();
    } else {
      cells.back() += c;
    }
  }
  if (in_quotes) {
    return std::nullopt;
  }
  return cells;
}

template <class T>
bool parseInteger(const std::string& s, T& out, int base = 10) {
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out, base);
  return !s.empty() && ec == std::errc() && end == s.data() + s.size();
}

bool parseNumber(const std::string& s, double& out) {
  if (s.empty()) {
    out = RunMetrics::kNone;
    return true;
  }
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && end == s.data() + s.size();
}

bool parseFlag(const std::string& s, bool& out) {
  if (s == "0" || s == "1") {
    out = s == "1";
    return true;
  }
  return false;
}

std::string hex16(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

/// x, y, z, yaw in RunMetrics::channels.
constexpr std::array<std::size_t, 4> kTrackingChannels = {0, 1, 2, 5};

}  // namespace

bool lostVehicle(bool failsafe, double post_fault_rms_m, double lost_rms_m) {
  return failsafe || !(post_fault_rms_m <= lost_rms_m);
}

void fillMetrics(Row& row, const RunMetrics& m, double lost_rms_m) {
  row.ok = true;
  // Containment is judged on the channels that track the user's reference (x, y, z, yaw), the same for every
  // controller. Roll and pitch track each controller's own attitude setpoint (the paper's filtered, the cascade's
  // raw), so their funnels do not compare across kinds.
  double ratio = 0.0;
  std::uint32_t events = 0;
  for (const std::size_t c : kTrackingChannels) {
    ratio = std::max(ratio, m.channels[c].max_funnel_ratio);
    events += m.channels[c].funnel_events;
  }
  row.max_funnel_ratio = ratio;
  row.funnel_events = events;
  row.failsafe = m.failsafe_steps > 0;
  row.contained = m.ended == RunEnd::Complete && m.failsafe_steps == 0 && m.non_finite_steps == 0 && events == 0;
  row.post_fault_rms_m = m.position_rms_post_fault_window;
  row.position_max_error_after_fault_m = m.position_max_error_after_fault;
  row.recovery_time_s = m.recovery_time_s;
  row.chattering = m.chattering_iadu[4] + m.chattering_iadu[5] + m.chattering_iadu[6];
  const double period_s = static_cast<double>(task::periodUs(m.control_rate_hz)) * 1e-6;
  row.saturated_time_s = static_cast<double>(m.saturated_steps) * period_s;
  row.lost = lostVehicle(row.failsafe, row.post_fault_rms_m, lost_rms_m);
  row.control_output_hash = m.control_output_hash;
}

std::string csvHeader(const std::vector<std::string>& draw_columns) {
  std::string h;
  for (const char* c : kLeadColumns) {
    h += (h.empty() ? "" : ",") + std::string(c);
  }
  for (const std::string& c : draw_columns) {
    h += "," + quoted(c);
  }
  for (const char* c : kTailColumns) {
    h += "," + std::string(c);
  }
  return h;
}

std::string csvLine(const Row& r) {
  std::vector<std::string> cells = {std::to_string(r.run), quoted(r.controller), std::to_string(r.seed),
                                    r.ok ? "ok" : "failed", quoted(r.reason)};
  for (const std::string& d : r.draws) {
    cells.push_back(quoted(d));
  }
  cells.push_back(r.feasible ? "1" : "0");
  cells.push_back(quoted(r.infeasible_reason));
  cells.push_back(r.contained ? "1" : "0");
  if (r.ok) {
    cells.push_back(formatNumber(r.max_funnel_ratio));
    cells.push_back(std::to_string(r.funnel_events));
    cells.push_back(formatNumber(r.post_fault_rms_m));
    cells.push_back(formatNumber(r.position_max_error_after_fault_m));
    cells.push_back(formatNumber(r.recovery_time_s));
    cells.push_back(formatNumber(r.chattering));
    cells.push_back(formatNumber(r.saturated_time_s));
    cells.push_back(r.failsafe ? "1" : "0");
    cells.push_back(r.lost ? "1" : "0");
    cells.push_back(hex16(r.control_output_hash));
  } else {
    cells.insert(cells.end(), 10, std::string());
  }
  std::string line;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    line += (i == 0 ? "" : ",") + cells[i];
  }
  return line;
}

std::optional<Row> parseCsvLine(const std::string& line, std::size_t draw_count) {
  const std::optional<std::vector<std::string>> split = splitCsv(line);
  if (!split || split->size() != kLeadColumns.size() + draw_count + kTailColumns.size()) {
    return std::nullopt;
  }
  const std::vector<std::string>& c = *split;
  Row r;
  if (!parseInteger(c[0], r.run) || c[1].empty() || !parseInteger(c[2], r.seed) || (c[3] != "ok" && c[3] != "failed")) {
    return std::nullopt;
  }
  r.controller = c[1];
  r.ok = c[3] == "ok";
  r.reason = c[4];
  std::size_t i = kLeadColumns.size();
  r.draws.assign(c.begin() + static_cast<std::ptrdiff_t>(i), c.begin() + static_cast<std::ptrdiff_t>(i + draw_count));
  i += draw_count;
  if (!parseFlag(c[i], r.feasible) || !parseFlag(c[i + 2], r.contained)) {
    return std::nullopt;
  }
  r.infeasible_reason = c[i + 1];
  i += 3;
  if (!r.ok) {
    for (std::size_t k = i; k < c.size(); ++k) {
      if (!c[k].empty()) {
        return std::nullopt;
      }
    }
    return r;
  }
  if (!parseNumber(c[i], r.max_funnel_ratio) || !parseInteger(c[i + 1], r.funnel_events) ||
      !parseNumber(c[i + 2], r.post_fault_rms_m) || !parseNumber(c[i + 3], r.position_max_error_after_fault_m) ||
      !parseNumber(c[i + 4], r.recovery_time_s) || !parseNumber(c[i + 5], r.chattering) ||
      !parseNumber(c[i + 6], r.saturated_time_s) || !parseFlag(c[i + 7], r.failsafe) || !parseFlag(c[i + 8], r.lost) ||
      c[i + 9].size() != 16 || !parseInteger(c[i + 9], r.control_output_hash, 16)) {
    return std::nullopt;
  }
  return r;
}

std::vector<Row> readShardFile(const std::filesystem::path& file, const std::string& header, std::size_t draw_count,
                               bool* torn) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw ConfigError(file.string() + ": cannot be read");
  }
  std::ostringstream s;
  s << in.rdbuf();
  const std::string text = s.str();
  std::vector<Row> rows;
  if (torn != nullptr) {
    *torn = false;
  }
  std::size_t begin = 0;
  std::size_t number = 0;
  while (begin < text.size()) {
    const std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) {  // a writer killed mid-line: the row was not finished
      if (torn != nullptr) {
        *torn = true;
      }
      break;
    }
    const std::string line = text.substr(begin, end - begin);
    ++number;
    if (number == 1) {
      if (line != header) {
        throw ConfigError(file.string() + ": line 1: the header is not this campaign's (expected \"" +
                          printable(header.substr(0, 200)) + (header.size() > 200 ? "..." : "") +
                          "\"); is the folder another campaign's?");
      }
    } else {
      std::optional<Row> row = parseCsvLine(line, draw_count);
      if (!row) {
        throw ConfigError(file.string() + ": line " + std::to_string(number) +
                          ": not a row of this campaign (expected " + std::to_string(draw_count) +
                          " draw cells and the metrics as funnel-campaign writes them)");
      }
      rows.push_back(std::move(*row));
    }
    begin = end + 1;
  }
  if (number == 0 && torn != nullptr && !text.empty()) {
    *torn = true;
  }
  return rows;
}

void sortRows(std::vector<Row>& rows, const std::vector<std::string>& controllers) {
  auto rank = [&](const std::string& kind) {
    return static_cast<std::size_t>(std::find(controllers.begin(), controllers.end(), kind) - controllers.begin());
  };
  std::stable_sort(rows.begin(), rows.end(), [&](const Row& a, const Row& b) {
    return a.run != b.run ? a.run < b.run : rank(a.controller) < rank(b.controller);
  });
}

std::string reflyCommand(const std::string& campaign_arg, std::uint64_t run, const std::string& controller) {
  const std::string r = std::to_string(run);
  return "funnel-campaign --campaign " + campaign_arg + " --out replay-" + r + "-" + controller + " --only " + r +
         " --controller " + controller;
}

namespace {

nlohmann::json numberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

/// p50, p95, p99, max (nearest rank) of @p values, and how many there are.
nlohmann::json percentileBlock(const std::vector<double>& values) {
  nlohmann::json j;
  for (const auto& [key, p] : {std::pair<const char*, double>{"p50", 50.0}, {"p95", 95.0}, {"p99", 99.0}}) {
    const std::optional<double> v = nearestRankPercentile(values, p);
    j[key] = v ? numberOrNull(*v) : nlohmann::json(nullptr);
  }
  const std::optional<double> max = nearestRankPercentile(values, 100.0);
  j["max"] = max ? numberOrNull(*max) : nlohmann::json(nullptr);
  j["n"] = values.size();
  return j;
}

/// The figures of one controller over @p rows.
nlohmann::json block(const std::vector<const Row*>& rows) {
  std::uint64_t contained = 0;
  std::uint64_t failed = 0;
  std::vector<double> rms;
  std::vector<double> ratio;
  std::vector<double> recovery;
  std::vector<double> chattering;
  std::vector<double> saturated;
  // Not defined on an ok row: the run never reached its window, or never settled; worse than any value.
  auto worst = [](double v) { return std::isnan(v) ? std::numeric_limits<double>::infinity() : v; };
  std::uint64_t lost = 0;
  for (const Row* r : rows) {
    contained += r->contained ? 1U : 0U;
    if (!r->ok) {
      ++failed;
      continue;
    }
    lost += r->lost ? 1U : 0U;
    // A run that failed safe flew its window only up to the failsafe: its RMS is not the window's.
    rms.push_back(r->failsafe ? std::numeric_limits<double>::infinity() : worst(r->post_fault_rms_m));
    ratio.push_back(worst(r->max_funnel_ratio));
    recovery.push_back(worst(r->recovery_time_s));
    chattering.push_back(worst(r->chattering));
    saturated.push_back(worst(r->saturated_time_s));
  }
  nlohmann::json j;
  const Interval ci = clopperPearson(contained, rows.size());
  j["containment"] = {
      {"rate", rows.empty() ? nlohmann::json(nullptr)
                            : nlohmann::json(static_cast<double>(contained) / static_cast<double>(rows.size()))},
      {"lower95", ci.lower},
      {"upper95", ci.upper},
      {"contained", contained},
      {"runs", rows.size()}};
  j["post_fault_rms_m"] = percentileBlock(rms);
  j["max_funnel_ratio"] = percentileBlock(ratio);
  j["recovery_time_s"] = percentileBlock(recovery);
  j["chattering"] = percentileBlock(chattering);
  j["saturated_time_s"] = percentileBlock(saturated);
  j["failed"] = failed;
  j["lost"] = lost;
  return j;
}

using RowsByRun = std::map<std::pair<std::uint64_t, std::string>, const Row*>;

/// Per other controller, how many of @p mine (the rows of @p kind) lost the vehicle in a draw where that controller
/// kept it (an ok row of the same run, not lost).
nlohmann::json lostWhereKept(const std::string& kind, const std::vector<const Row*>& mine,
                             const std::vector<std::string>& controllers, const RowsByRun& by_run) {
  nlohmann::json j = nlohmann::json::object();
  for (const std::string& other : controllers) {
    if (other == kind) {
      continue;
    }
    std::uint64_t n = 0;
    for (const Row* r : mine) {
      const auto it = by_run.find({r->run, other});
      n += r->ok && r->lost && it != by_run.end() && it->second->ok && !it->second->lost ? 1U : 0U;
    }
    j[other] = n;
  }
  return j;
}

}  // namespace

nlohmann::json summarize(const Campaign& campaign, const std::vector<Row>& rows, const std::string& campaign_arg) {
  nlohmann::json j;
  j["campaign"] = campaign.name;
  j["runs"] = campaign.runs;
  j["seed"] = campaign.seed;
  j["controller_order"] = campaign.controllers;
  j["default_controller"] = campaign.default_controller;
  j["post_fault_window_s"] = campaign.post_fault_window_s;
  j["percentiles"] = "nearest rank over the ok rows; null: not defined on some row beyond the rank (docs/campaigns.md)";
  j["interval"] = "Clopper-Pearson exact, 95 %";
  std::uint64_t feasible_runs = 0;
  for (const Row& r : rows) {
    if (r.controller == campaign.controllers.front() && r.feasible) {
      ++feasible_runs;
    }
  }
  j["feasible_runs"] = feasible_runs;
  j["lost_rms_m"] = campaign.lost_rms_m;
  RowsByRun by_run;
  for (const Row& r : rows) {
    by_run[{r.run, r.controller}] = &r;
  }
  j["controllers"] = nlohmann::json::object();
  for (const std::string& kind : campaign.controllers) {
    std::vector<const Row*> all;
    std::vector<const Row*> feasible;
    nlohmann::json failing = nlohmann::json::array();
    for (const Row& r : rows) {
      if (r.controller != kind) {
        continue;
      }
      all.push_back(&r);
      if (r.feasible) {
        feasible.push_back(&r);
      }
      if (!r.contained) {
        nlohmann::json f = {{"run", r.run},
                            {"seed", r.seed},
                            {"status", r.ok ? "ok" : "failed"},
                            {"feasible", r.feasible},
                            {"command", reflyCommand(campaign_arg, r.run, kind)}};
        if (!r.ok) {
          f["reason"] = r.reason;
        }
        failing.push_back(std::move(f));
      }
    }
    nlohmann::json c = block(all);  // the all-runs figures at the documented keys (docs/campaigns.md)
    c["all"] = block(all);
    c["feasible"] = block(feasible);
    c["all"]["lost_where_kept"] = lostWhereKept(kind, all, campaign.controllers, by_run);
    c["feasible"]["lost_where_kept"] = lostWhereKept(kind, feasible, campaign.controllers, by_run);
    c["lost_where_kept"] = c["all"]["lost_where_kept"];
    c["failing_runs"] = std::move(failing);
    j["controllers"][kind] = std::move(c);
  }
  return j;
}

}  // namespace funnelfc::sim::campaign
