#include "funnelfc/sim/campaign/engine.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "funnelfc/output/staged_output.hpp"
#include "funnelfc/sim/campaign/feasibility.hpp"
#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/text/printable.hpp"

namespace funnelfc::sim::campaign {
namespace {

using Clock = std::chrono::steady_clock;
using RowKey = std::pair<std::uint64_t, std::string>;

std::string hex16(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::string readText(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Writes @p text to @p path beside it (a name of this process's own) and renames it into place.
void writeBeside(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::path tmp = path;
  tmp += ".partial." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    out.flush();
    if (!out) {
      throw ConfigError(tmp.string() + ": cannot write");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw ConfigError(path.string() + ": cannot be put into place (" + ec.message() + ")");
  }
}

/// The shard files of @p out, by name.
std::vector<std::filesystem::path> shardFiles(const std::filesystem::path& out) {
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(out / "shards", ec)) {
    if (entry.is_regular_file() && entry.path().extension() == ".csv") {
      files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

/// A shard file opened for appending, locked against a second writer; a torn last line is cut off.
class ShardFile {
 public:
  ShardFile(const std::filesystem::path& path, const std::string& header)
      : path_(path), fd_(::open(path.c_str(), O_RDWR | O_CREAT | O_APPEND | O_CLOEXEC, 0644)) {
    if (fd_ < 0) {
      throw ConfigError(path.string() + ": cannot open (" + std::strerror(errno) + ")");
    }
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd_);
      throw ConfigError(path.string() + ": another funnel-campaign is writing this shard (expected one writer)");
    }
    const std::string text = readText(path);
    const std::size_t keep = text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1;
    if (keep != text.size() && ::ftruncate(fd_, static_cast<off_t>(keep)) != 0) {
      throw ConfigError(path.string() + ": cannot cut its torn last line (" + std::strerror(errno) + ")");
    }
    if (keep == 0) {
      append(header);
    }
  }
  ~ShardFile() {
    if (fd_ >= 0) {
      ::close(fd_);
    }
  }
  ShardFile(const ShardFile&) = delete;
  ShardFile& operator=(const ShardFile&) = delete;
  ShardFile(ShardFile&&) = delete;
  ShardFile& operator=(ShardFile&&) = delete;

  /// One line, in one write(2): a killed process leaves whole lines, or none.
  void append(const std::string& line) {
    const std::string text = line + "\n";
    std::size_t written = 0;
    while (written < text.size()) {
      const ssize_t n = ::write(fd_, text.data() + written, text.size() - written);
      if (n < 0 && errno == EINTR) {
        continue;
      }
      if (n <= 0) {
        throw ConfigError(path_.string() + ": cannot write (" + std::strerror(errno) + ")");
      }
      written += static_cast<std::size_t>(n);
    }
  }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
};

std::map<RowKey, Row> rowsOf(const Campaign& c, const std::filesystem::path& out, bool strict) {
  const std::string header = csvHeader(c.drawColumns());
  const std::size_t draws = c.drawColumns().size();
  std::map<RowKey, Row> rows;
  std::map<RowKey, std::filesystem::path> where;
  for (const std::filesystem::path& file : shardFiles(out)) {
    for (Row& row : readShardFile(file, header, draws)) {
      if (row.run >= c.runs ||
          std::find(c.controllers.begin(), c.controllers.end(), row.controller) == c.controllers.end()) {
        continue;  // another --runs or controller list: not this campaign's row
      }
      RowKey key{row.run, row.controller};
      auto [it, inserted] = rows.emplace(key, row);
      if (!inserted && strict && csvLine(it->second) != csvLine(row)) {
        throw ConfigError(file.string() + ": run " + std::to_string(row.run) + " of " + row.controller +
                          " differs from its row in " + where[key].string() +
                          " (expected the same row: is one of them another campaign's?)");
      }
      where.emplace(key, file);
    }
  }
  return rows;
}

}  // namespace

Shard parseShard(const std::string& text) {
  const std::size_t slash = text.find('/');
  Shard s;
  auto parse = [](const std::string& part, std::uint64_t& v) {
    const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), v);
    return !part.empty() && ec == std::errc() && end == part.data() + part.size();
  };
  if (slash == std::string::npos || !parse(text.substr(0, slash), s.index) || !parse(text.substr(slash + 1), s.count) ||
      s.count == 0 || s.index >= s.count) {
    throw ConfigError("--shard: value \"" + printable(text) + "\" is not allowed (expected K/N with 0 <= K < N)");
  }
  return s;
}

Row flyRow(const Campaign& c, const Draw& draw, const std::string& controller, RunOptions options) {
  Row row;
  row.run = draw.run;
  row.controller = controller;
  row.seed = draw.seed;
  for (const FieldValue& v : draw.values) {
    for (std::string& cell : formatValue(v)) {
      row.draws.push_back(std::move(cell));
    }
  }
  std::optional<Scenario> scenario;
  try {
    scenario.emplace(loadMaterialized(c, materialize(c, draw, controller)));
  } catch (const ConfigError& e) {
    row.ok = false;
    row.reason = text::oneLine(e.what());
    row.infeasible_reason = "not computed: the scenario did not load";
    return row;
  }
  const Feasibility f = checkFeasibility(*scenario);
  row.feasible = f.feasible;
  row.infeasible_reason = f.reason;
  options.post_fault_window_s = c.post_fault_window_s;
  try {
    const RunResult result = runScenario(*scenario, options);
    fillMetrics(row, result.metrics, c.lost_rms_m);
  } catch (const RunInterrupted&) {
    throw;
  } catch (const RunError& e) {
    if (!options.out_dir.empty() && std::string(e.what()).find(options.out_dir.string()) != std::string::npos) {
      throw;  // the output folder, not the run: the user's to fix
    }
    row.ok = false;
    row.reason = text::oneLine(e.what());
  } catch (const ConfigError& e) {
    row.ok = false;
    row.reason = text::oneLine(e.what());
  }
  return row;
}

void prepareOutput(const Campaign& c, const std::filesystem::path& out) {
  std::error_code ec;
  const std::filesystem::path marker = out / "campaign.json";
  nlohmann::json mine = {{"campaign", c.name}, {"fingerprint", hex16(c.fingerprint)}};
  if (std::filesystem::exists(out, ec)) {
    if (!std::filesystem::is_directory(out, ec)) {
      throw ConfigError("--out: " + out.string() + " is not a folder (expected a campaign folder or a new path)");
    }
    if (std::filesystem::exists(marker, ec)) {
      nlohmann::json theirs;
      try {
        theirs = nlohmann::json::parse(readText(marker));
      } catch (const nlohmann::json::exception&) {
        throw ConfigError(marker.string() + ": not a campaign marker (expected the JSON funnel-campaign writes)");
      }
      if (theirs.value("fingerprint", std::string()) != mine["fingerprint"].get<std::string>()) {
        throw ConfigError("--out: " + out.string() + " holds another campaign (\"" +
                          printable(theirs.value("campaign", std::string("?"))) +
                          "\", or this one's files or seed changed since; expected a new folder or this campaign's)");
      }
    } else if (!std::filesystem::is_empty(out, ec)) {
      throw ConfigError("--out: " + out.string() +
                        " holds files that are not a campaign's (expected a new or empty folder)");
    }
  }
  std::filesystem::create_directories(out / "shards", ec);
  if (ec) {
    throw ConfigError("--out: cannot make " + (out / "shards").string() + " (" + ec.message() + ")");
  }
  if (!std::filesystem::exists(marker, ec)) {
    writeBeside(marker, mine.dump(2) + "\n");
  }
}

Progress runShard(const Campaign& c, const std::filesystem::path& out, const Shard& shard, unsigned jobs,
                  const std::atomic<bool>* stop, const ProgressFn& progress) {
  const std::string header = csvHeader(c.drawColumns());
  ShardFile file(out / "shards" / (std::to_string(shard.index) + ".csv"), header);
  const std::map<RowKey, Row> done = rowsOf(c, out, false);
  std::vector<RowKey> pending;
  Progress p;
  for (std::uint64_t run = shard.index; run < c.runs; run += shard.count) {
    for (const std::string& kind : c.controllers) {
      if (done.contains({run, kind})) {
        ++p.kept;
      } else {
        pending.emplace_back(run, kind);
      }
    }
  }
  p.total = pending.size();
  std::atomic<std::size_t> next{0};
  std::atomic<std::uint64_t> finished{0};
  std::atomic<bool> abort{false};
  std::mutex mutex;  // the file, the first error, the end
  std::condition_variable ended;
  std::exception_ptr error;
  bool interrupted = false;
  const auto t0 = Clock::now();
  auto stopped = [&] { return (stop != nullptr && stop->load()) || abort.load(); };
  auto worker = [&] {
    RunOptions options;
    options.stop = stop;
    while (!stopped()) {
      const std::size_t i = next.fetch_add(1);
      if (i >= pending.size()) {
        break;
      }
      try {
        const Row row = flyRow(c, drawRun(c, pending[i].first), pending[i].second, options);
        const std::lock_guard<std::mutex> lock(mutex);
        file.append(csvLine(row));
        finished.fetch_add(1);
      } catch (const RunInterrupted&) {
        const std::lock_guard<std::mutex> lock(mutex);
        interrupted = true;
        break;
      } catch (...) {
        const std::lock_guard<std::mutex> lock(mutex);
        if (!error) {
          error = std::current_exception();
        }
        abort.store(true);
        break;
      }
    }
  };
  const unsigned threads =
      std::max(1U, std::min<unsigned>(jobs, static_cast<unsigned>(std::max<std::size_t>(pending.size(), 1))));
  std::vector<std::thread> pool;
  pool.reserve(threads);
  for (unsigned t = 0; t < threads; ++t) {
    pool.emplace_back(worker);
  }
  std::atomic<bool> all_done{false};
  auto snapshot = [&] {
    Progress now = p;
    now.done = finished.load();
    now.elapsed_s = std::chrono::duration<double>(Clock::now() - t0).count();
    now.flown_s = static_cast<double>(now.done) * c.duration_s;
    return now;
  };
  std::thread reporter([&] {
    std::unique_lock<std::mutex> lock(mutex);
    while (!all_done.load()) {
      ended.wait_for(lock, std::chrono::seconds(1));
      if (!all_done.load() && progress) {
        lock.unlock();
        progress(snapshot());
        lock.lock();
      }
    }
  });
  for (std::thread& t : pool) {
    t.join();
  }
  {
    const std::lock_guard<std::mutex> lock(mutex);
    all_done.store(true);
  }
  ended.notify_all();
  reporter.join();
  if (error) {
    std::rethrow_exception(error);
  }
  p = snapshot();
  if (interrupted || (stop != nullptr && stop->load() && p.done < p.total)) {
    throw RunInterrupted("interrupted: " + std::to_string(p.done + p.kept) + " of " + std::to_string(p.total + p.kept) +
                         " rows of this shard are kept in " + (out / "shards").string() + "; the same command resumes");
  }
  return p;
}

std::vector<Row> collectRows(const Campaign& c, const std::filesystem::path& out) {
  std::map<RowKey, Row> map = rowsOf(c, out, true);
  std::vector<Row> rows;
  rows.reserve(map.size());
  for (auto& [key, row] : map) {
    rows.push_back(std::move(row));
  }
  sortRows(rows, c.controllers);
  return rows;
}

std::uint64_t rowsHeld(const Campaign& c, const std::filesystem::path& out) { return rowsOf(c, out, false).size(); }

void writeFileBeside(const std::filesystem::path& path, const std::string& text) { writeBeside(path, text); }

std::uint64_t missingRows(const Campaign& c, const std::vector<Row>& rows) {
  return c.runs * c.controllers.size() - rows.size();
}

std::string runsCsv(const Campaign& c, const std::vector<Row>& rows) {
  std::string text = csvHeader(c.drawColumns()) + "\n";
  for (const Row& r : rows) {
    text += csvLine(r) + "\n";
  }
  return text;
}

void merge(const Campaign& c, const std::filesystem::path& out, const std::string& campaign_arg) {
  const std::vector<Row> rows = collectRows(c, out);
  if (const std::uint64_t missing = missingRows(c, rows); missing > 0) {
    throw RunError("--out: " + out.string() + "/shards holds " + std::to_string(rows.size()) + " of " +
                   std::to_string(c.runs * c.controllers.size()) + " rows (" + std::to_string(missing) +
                   " missing; run the campaign again to fly them)");
  }
  const std::string csv = runsCsv(c, rows);
  const std::string summary = summarize(c, rows, campaign_arg).dump(2) + "\n";
  try {
    for (const auto& [name, text] :
         {std::pair<const char*, const std::string*>{"runs.csv", &csv}, {"summary.json", &summary}}) {
      output::StagedOutput file(out / name, output::OutputKind::File, output::Replace::Allow, "--out");
      {
        std::ofstream s(file.path(), std::ios::binary);
        s << *text;
        s.flush();
        if (!s) {
          throw ConfigError(file.path().string() + ": cannot write");
        }
      }
      file.commit();
    }
  } catch (const output::OutputError& e) {
    throw ConfigError(e.what());
  }
}

std::string shellLine(const std::vector<std::string>& words) {
  std::string line;
  for (const std::string& w : words) {
    const bool plain = !w.empty() && w.find_first_not_of(
                                         "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                         "0123456789_-./=:{}") == std::string::npos;
    std::string q = plain ? w : "'";
    if (!plain) {
      for (const char ch : w) {
        q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
      }
      q += "'";
    }
    line += (line.empty() ? "" : " ") + q;
  }
  return line;
}

std::vector<std::string> shardCommand(const std::string& exe, const std::string& campaign_file, const std::string& out,
                                      const std::string& shard_text, std::optional<std::uint64_t> runs) {
  std::vector<std::string> words = {exe,       "--campaign", campaign_file, "--out", out,
                                    "--shard", shard_text,   "--jobs",      "1",     "--quiet"};
  if (runs) {
    words.emplace_back("--runs");
    words.push_back(std::to_string(*runs));
  }
  return words;
}

std::vector<std::string> parallelCommand(const std::string& exe, const std::string& campaign_file,
                                         const std::string& out, std::uint64_t shards, unsigned jobs,
                                         std::optional<std::uint64_t> runs) {
  // --resume-failed: a job the log lists as done is not run again, one that failed (a killed shard) is; a shard
  // run again flies only the rows its file lacks. --quote: the words reach the shard as they are (no shell).
  std::vector<std::string> words = {
      "parallel",        "--joblog", (std::filesystem::path(out) / "parallel.log").string(),
      "--resume-failed", "--halt",   "never",
      "--quote",         "-j",       std::to_string(jobs)};
  for (std::string& w : shardCommand(exe, campaign_file, out, "{}/" + std::to_string(shards), runs)) {
    words.push_back(std::move(w));
  }
  words.emplace_back(":::");
  for (std::uint64_t k = 0; k < shards; ++k) {
    words.push_back(std::to_string(k));
  }
  return words;
}

std::string sbatchScript(const std::string& exe, const std::string& campaign_file, const std::string& out,
                         const std::string& name, std::uint64_t shards, std::optional<std::uint64_t> runs) {
  const std::string n = std::to_string(shards);
  std::vector<std::string> words = shardCommand(exe, campaign_file, out, "SHARDPLACEHOLDER", runs);
  std::string line = shellLine(words);
  const std::string shard_arg = "\"${SLURM_ARRAY_TASK_ID}/" + n + "\"";
  line.replace(line.find("SHARDPLACEHOLDER"), std::string("SHARDPLACEHOLDER").size(), shard_arg);
  std::string s;
  s += "#!/bin/bash\n";
  s += "# funnel-campaign \"" + text::oneLine(name) + "\": " + n +
       " shards as a Slurm job array; task K flies shard K/" + n + " into " + out + "/shards/K.csv.\n";
  s += "#SBATCH --job-name=funnel-campaign\n";
  s += "#SBATCH --array=0-" + std::to_string(shards - 1) + "\n";
  s += "#SBATCH --ntasks=1\n";
  s += "#SBATCH --cpus-per-task=1\n";
  s += "#SBATCH --output=" + out + "/slurm-%A_%a.out\n";
  s += "set -euo pipefail\n";
  s += "exec " + line + "\n";
  return s;
}

}  // namespace funnelfc::sim::campaign
