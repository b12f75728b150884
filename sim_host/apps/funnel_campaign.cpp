// funnel-campaign: Monte Carlo evaluation campaigns — a scenario's dispersions flown by each controller, in-process
// on all cores, as GNU parallel jobs or as a Slurm job array, into runs.csv and summary.json (docs/campaigns.md).

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "cli.hpp"
#include "funnelfc/sim/campaign/campaign.hpp"
#include "funnelfc/sim/campaign/engine.hpp"
#include "funnelfc/sim/campaign/results.hpp"
#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/sim/runner.hpp"
#include "funnelfc/text/printable.hpp"
#include "progress.hpp"

namespace {

namespace cmp = funnelfc::sim::campaign;
using funnelfc::sim::ConfigError;
using funnelfc::sim::RunError;

using funnelfc::apps::g_stop;
using funnelfc::apps::installStopHandlers;
using funnelfc::apps::ProgressLine;

constexpr int kExitInterrupted = 130;
constexpr int kExitIncomplete = 1;
constexpr double kReferenceFlightS = 80.0;  ///< the throughput is reported in runs of the paper's 80 s

void printThroughput(std::uint64_t rows, double elapsed_s, double run_duration_s, const std::string& how) {
  const double rate = elapsed_s > 0.0 ? static_cast<double>(rows) / elapsed_s : 0.0;
  std::printf("funnel-campaign: %llu rows flown in %.1f s (%s): %.2f runs/s, %.2f per second in %.0f-s flights\n",
              static_cast<unsigned long long>(rows), elapsed_s, how.c_str(), rate,
              rate * run_duration_s / kReferenceFlightS, kReferenceFlightS);
}

void printSummary(const cmp::Campaign& c, const std::filesystem::path& out) {
  const std::vector<cmp::Row> rows = cmp::collectRows(c, out);
  for (const std::string& kind : c.controllers) {
    std::uint64_t n = 0;
    std::uint64_t contained = 0;
    std::uint64_t failed = 0;
    for (const cmp::Row& r : rows) {
      if (r.controller == kind) {
        ++n;
        contained += r.contained ? 1U : 0U;
        failed += r.ok ? 0U : 1U;
      }
    }
    std::printf("  %-12s contained %llu of %llu (%.1f %%), failed %llu\n", kind.c_str(),
                static_cast<unsigned long long>(contained), static_cast<unsigned long long>(n),
                n > 0 ? 100.0 * static_cast<double>(contained) / static_cast<double>(n) : 0.0,
                static_cast<unsigned long long>(failed));
  }
  std::printf("  %s (runs.csv, summary.json)\n", out.string().c_str());
}

/// Runs @p words (no shell), printing the campaign's progress from its shard files once a second; returns the
/// exit status (128 + signal when killed).
int runChild(const std::vector<std::string>& words, const cmp::Campaign& c, const std::filesystem::path& out,
             bool quiet) {
  std::vector<std::string> copy = words;
  std::vector<char*> argv;
  argv.reserve(copy.size() + 1);
  for (std::string& w : copy) {
    argv.push_back(w.data());
  }
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawnp(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) {
    throw RunError(words[0] + ": cannot be started (is it installed?)");
  }
  const std::uint64_t total = c.runs * c.controllers.size();
  const std::uint64_t before = cmp::rowsHeld(c, out);
  ProgressLine line(!quiet, "rows", "runs/s");
  auto next = std::chrono::steady_clock::now();
  int raw = 0;
  while (waitpid(pid, &raw, WNOHANG) == 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (line.shown() && std::chrono::steady_clock::now() >= next) {
      line.update(static_cast<double>(cmp::rowsHeld(c, out) - before), static_cast<double>(total - before));
      next += std::chrono::milliseconds(500);
    }
  }
  line.clear();
  if (WIFEXITED(raw)) {
    return WEXITSTATUS(raw);
  }
  return WIFSIGNALED(raw) ? 128 + WTERMSIG(raw) : 1;
}

bool onPath(const std::string& tool) {
  const char* path = std::getenv("PATH");
  std::string dirs = path != nullptr ? path : "/usr/bin:/bin";
  std::size_t begin = 0;
  while (begin <= dirs.size()) {
    const std::size_t end = std::min(dirs.find(':', begin), dirs.size());
    const std::filesystem::path candidate = std::filesystem::path(dirs.substr(begin, end - begin)) / tool;
    if (access(candidate.c_str(), X_OK) == 0) {
      return true;
    }
    begin = end + 1;
  }
  return false;
}

/// --only RUN --controller KIND: the run alone, with its recordings, its runs.csv row and its scenario file.
int reflyOne(const cmp::Campaign& c, const std::filesystem::path& out, std::uint64_t run, const std::string& kind) {
  std::error_code ec;
  if (std::filesystem::exists(out, ec)) {
    throw ConfigError("--out: " + out.string() + " exists (expected a new folder for the re-flown run)");
  }
  const cmp::Draw draw = cmp::drawRun(c, run);
  funnelfc::sim::RunOptions options;
  options.out_dir = out;
  options.stop = &g_stop;
  const cmp::Row row = cmp::flyRow(c, draw, kind, options);
  std::filesystem::create_directories(out, ec);
  cmp::writeFileBeside(out / "scenario.toml", cmp::standaloneScenarioText(c, cmp::materialize(c, draw, kind)));
  cmp::writeFileBeside(out / "runs.csv", cmp::runsCsv(c, {row}));
  std::printf("funnel-campaign: run %llu of %s, seed %llu: %s%s%s\n", static_cast<unsigned long long>(run),
              kind.c_str(), static_cast<unsigned long long>(row.seed), row.ok ? "flown" : "failed: ",
              row.ok ? (row.contained ? ", contained" : ", not contained") : row.reason.c_str(),
              row.feasible ? "" : (" (infeasible: " + row.infeasible_reason + ")").c_str());
  std::printf("  %s (telemetry.csv, flight.ulg, metrics.json, runs.csv, scenario.toml)\n", out.string().c_str());
  return row.ok ? 0 : kExitIncomplete;
}

}  // namespace

// NOLINTNEXTLINE(bugprone-exception-escape): CLI11's setup and std::bad_alloc only, outside the try block
int main(int argc, char** argv) {
  CLI::App app{"funnel-campaign: Monte Carlo evaluation campaigns of funnelfc's controllers"};
  std::string campaign_file;
  std::string out_dir;
  std::optional<std::uint64_t> runs;
  std::string engine = "local";
  std::optional<unsigned> jobs;
  std::optional<std::uint64_t> shards;
  std::string shard_text;
  bool merge_only = false;
  std::optional<std::uint64_t> only;
  std::string controller;
  bool quiet = false;
  app.add_option("--campaign", campaign_file, "campaign file (TOML)")->required();
  app.add_option("--out", out_dir, "campaign folder: shards/, runs.csv, summary.json")->required();
  app.add_option("--runs", runs, "override the campaign's number of runs");
  app.add_option("--engine", engine, "local (threads, default), parallel (GNU parallel jobs) or slurm (job array)");
  app.add_option("--jobs", jobs, "threads (local) or parallel jobs at a time (default: the machine's cores)");
  app.add_option("--shards", shards, "parallel, slurm: how many shard jobs (default: --jobs)");
  app.add_option("--shard", shard_text, "fly shard K/N alone (runs i with i % N == K) into DIR/shards/K.csv");
  app.add_flag("--merge", merge_only, "merge what the shard files hold into runs.csv and summary.json");
  app.add_option("--only", only, "re-fly this run alone with its recordings (with --controller)");
  app.add_option("--controller", controller, "with --only: the controller kind to fly");
  app.add_flag("--quiet", quiet, "no progress lines");
  if (const std::optional<int> done = funnelfc::apps::parseCommandLine(app, argc, argv, "funnel-campaign")) {
    return *done;
  }

  try {
    if (out_dir.empty()) {
      throw ConfigError("--out: value \"\" is not allowed (expected a path to a campaign folder)");
    }
    if (engine != "local" && engine != "parallel" && engine != "slurm") {
      throw ConfigError("--engine: value \"" + funnelfc::sim::printable(engine) +
                        "\" is not allowed (expected \"local\", \"parallel\" or \"slurm\")");
    }
    if (jobs && (*jobs == 0 || *jobs > 4096)) {
      throw ConfigError("--jobs: value " + std::to_string(*jobs) + " is not allowed (expected 1 to 4096)");
    }
    if (shards && (*shards == 0 || *shards > 100000)) {
      throw ConfigError("--shards: value " + std::to_string(*shards) + " is not allowed (expected 1 to 100000)");
    }
    if (shards && engine == "local") {
      throw ConfigError("--shards: only with --engine parallel or slurm");
    }
    const bool sharded = app.count("--shard") > 0;
    const int modes = (sharded ? 1 : 0) + (merge_only ? 1 : 0) + (only ? 1 : 0);
    if (modes > 1) {
      throw ConfigError("--shard, --merge, --only: one at a time");
    }
    if (modes == 1 && app.count("--engine") > 0) {
      throw ConfigError(std::string(sharded      ? "--shard"
                                    : merge_only ? "--merge"
                                                 : "--only") +
                        ": not with --engine (it flies or merges in this process)");
    }
    if (only.has_value() != !controller.empty()) {
      throw ConfigError(only ? "--only: needs --controller KIND" : "--controller: only with --only RUN");
    }
    const std::optional<cmp::Shard> shard =
        sharded ? std::optional<cmp::Shard>(cmp::parseShard(shard_text)) : std::nullopt;
    const cmp::Campaign c = cmp::loadCampaign(campaign_file, runs);
    const std::filesystem::path out = std::filesystem::absolute(out_dir);
    if (only) {
      if (*only >= c.runs) {
        throw ConfigError("--only: value " + std::to_string(*only) + " is not allowed (expected a run in [0, " +
                          std::to_string(c.runs - 1) + "])");
      }
      if (std::find(c.controllers.begin(), c.controllers.end(), controller) == c.controllers.end()) {
        std::string allowed;
        for (const std::string& k : c.controllers) {
          allowed += (allowed.empty() ? "\"" : ", \"") + k + "\"";
        }
        throw ConfigError("--controller: value \"" + funnelfc::sim::printable(controller) +
                          "\" is not allowed (expected one of the campaign's: " + allowed + ")");
      }
      installStopHandlers();
      return reflyOne(c, out, *only, controller);
    }
    if (merge_only) {
      std::error_code ec;
      if (!std::filesystem::exists(out / "campaign.json", ec)) {
        throw ConfigError("--out: " + out.string() + " is not a campaign folder (no campaign.json)");
      }
      cmp::prepareOutput(c, out);  // checks that it is this campaign's
      cmp::merge(c, out, campaign_file);
      if (!quiet) {
        printSummary(c, out);
      }
      return 0;
    }
    const unsigned threads = jobs.value_or(std::max(1U, std::thread::hardware_concurrency()));
    const std::string exe = std::filesystem::read_symlink("/proc/self/exe").string();
    const std::string campaign_abs = std::filesystem::absolute(campaign_file).string();
    if (engine == "parallel" && !onPath("parallel")) {
      throw ConfigError("--engine: value \"parallel\" needs GNU parallel (Debian package parallel), not found on PATH");
    }
    if (engine == "slurm" && !onPath("sbatch")) {
      throw ConfigError("--engine: value \"slurm\" needs sbatch (Debian package slurm-wlm), not found on PATH");
    }
    cmp::prepareOutput(c, out);
    installStopHandlers();
    const auto t0 = std::chrono::steady_clock::now();
    if (shard || engine == "local") {
      ProgressLine line(!quiet, "rows", "runs/s");
      cmp::ProgressFn progress;
      if (line.shown()) {
        progress = [&line](const cmp::Progress& p) {
          line.update(static_cast<double>(p.done), static_cast<double>(p.total));
        };
      }
      const cmp::Progress p = cmp::runShard(c, out, shard.value_or(cmp::Shard{}), threads, &g_stop, progress);
      line.clear();
      if (shard) {
        return 0;
      }
      cmp::merge(c, out, campaign_file);
      if (!quiet) {
        printThroughput(p.done, p.elapsed_s, c.duration_s, std::to_string(threads) + " threads");
        printSummary(c, out);
      }
      return 0;
    }
    const std::uint64_t shard_count = shards.value_or(threads);
    const std::uint64_t before = cmp::rowsHeld(c, out);
    int status = 0;
    if (engine == "parallel") {
      status =
          runChild(cmp::parallelCommand(exe, campaign_abs, out.string(), shard_count, threads, runs), c, out, quiet);
    } else {
      const std::filesystem::path script = out / "campaign.sbatch";
      cmp::writeFileBeside(script, cmp::sbatchScript(exe, campaign_abs, out.string(), c.name, shard_count, runs));
      status = runChild({"sbatch", "--wait", script.string()}, c, out, quiet);
    }
    if (g_stop.load()) {
      std::cerr << "funnel-campaign: interrupted; the finished rows are kept in " << (out / "shards").string()
                << " and the same command resumes\n";
      return kExitInterrupted;
    }
    if (status != 0) {
      std::cerr << "funnel-campaign: " << engine << " ended with status " << status
                << " (a shard failed or was killed); its finished rows are kept, and the same command resumes\n";
      return kExitIncomplete;
    }
    cmp::merge(c, out, campaign_file);
    if (!quiet) {
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      printThroughput(cmp::rowsHeld(c, out) - before, elapsed, c.duration_s,
                      std::to_string(shard_count) + " shards on " + engine);
      printSummary(c, out);
    }
    return 0;
  } catch (const funnelfc::sim::RunInterrupted& e) {
    std::cerr << "funnel-campaign: " << funnelfc::text::oneLine(e.what()) << '\n';
    return kExitInterrupted;
  } catch (const ConfigError& e) {
    std::cerr << "funnel-campaign: " << funnelfc::text::oneLine(e.what()) << '\n';
    return funnelfc::apps::kExitBadInput;
  } catch (const std::exception& e) {  // RunError (incomplete merge, a tool that cannot start) and the rest
    std::cerr << "funnel-campaign: " << funnelfc::text::oneLine(e.what()) << '\n';
    return kExitIncomplete;
  }
}
