// funnel-telemetry: records a vehicle's DDS telemetry to CSV (the runner's columns and formatting) and sends it
// commands. Works from any process or host that reaches the vehicle's DDS domain.
//
//   funnel-telemetry record --out telemetry.csv [--domain N] [--namespace quad0] [--duration S] [--samples N]
//   funnel-telemetry command <arm|disarm|start|stop|setpoint X Y Z YAW|scenario PATH> [--domain N] [--namespace NS]
//
// Exit status: 0 done (recording finished; command accepted), 1 nothing received, no answer, command rejected or
// an I/O error, 2 bad arguments (one line "funnel-telemetry: ...").

#include <unistd.h>
#include <CLI/CLI.hpp>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "cli.hpp"
#include "funnelfc/dds/ground_link.hpp"
#include "funnelfc/dds/security.hpp"
#include "funnelfc/dds/topics.hpp"
#include "funnelfc/output/staged_output.hpp"
#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/sim/recorder.hpp"
#include "funnelfc/text/printable.hpp"

namespace {

namespace dds = funnelfc::dds;
using Clock = std::chrono::steady_clock;
using funnelfc::sim::printable;

constexpr int kFailed = 1;
constexpr int kBadArguments = 2;

// NOLINTNEXTLINE(cppcoreguidelines-avoid-non-const-global-variables): set by the SIGINT/SIGTERM handler
std::atomic<bool> g_interrupted{false};

extern "C" void onSignal(int /*signal*/) { g_interrupted.store(true); }

void installSignalHandlers() {
  struct sigaction action {};
  action.sa_handler = onSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

/// A bad argument: one line, exit 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Common {
  std::int64_t domain = 0;
  std::string ns{dds::kDefaultNamespace};
  std::string profile;
  std::optional<std::string> enclave;  ///< DDS Security enclave; empty: none
};

void addCommon(CLI::App* app, Common& c) {
  app->add_option("--domain", c.domain, "DDS domain id, 0..232 (default 0)");
  app->add_option("--namespace", c.ns, "vehicle namespace: topics rt/<namespace>/... (default quad0)");
  app->add_option("--profile", c.profile, "Fast DDS XML profile file (see sim_host/dds/README.md)");
  app->add_option("--dds-security", c.enclave,
                  "DDS Security: this station's enclave folder (tools/dds_security_setup.sh makes one)");
}

void checkCommon(const Common& c) {
  if (auto e = dds::domainError(c.domain)) {
    throw UsageError("--" + *e);
  }
  if (auto e = dds::namespaceError(c.ns)) {
    throw UsageError("--" + *e);
  }
  if (!c.profile.empty() && !std::filesystem::is_regular_file(c.profile)) {
    throw UsageError("--profile: value \"" + printable(c.profile) + "\" is not allowed (no such file)");
  }
  if (c.enclave && c.enclave->empty()) {
    throw UsageError("--dds-security: value \"\" is not allowed (expected an enclave folder)");
  }
}

std::string describeStatus(const dds::StatusSample& s) {
  char line[160];
  std::snprintf(line, sizeof line,
                "mode %s, %s, failsafe reason %u, funnel events %u, commands %u accepted / %u rejected",
                funnelfc::hal::taskModeName(s.report.mode), s.report.running ? "running" : "not running",
                static_cast<unsigned>(s.report.failsafe_reason), s.report.funnel_events, s.commands_accepted,
                s.commands_rejected);
  return line;
}

// record

struct RecordOptions {
  Common common;
  std::string out;
  std::optional<double> duration_s;
  std::optional<std::uint64_t> samples;
  bool quiet = false;
  bool force = false;
};

/// Counts received samples and the losses between them from gaps in the publisher's sequence.
struct LossCounter {
  std::uint64_t received = 0;
  std::uint64_t lost = 0;
  std::uint64_t restarts = 0;  ///< the sequence went back: the publisher restarted
  std::optional<std::uint64_t> last;

  void add(std::uint64_t sequence, std::uint16_t decimation) {
    const std::uint64_t step = decimation > 0 ? decimation : 1U;
    if (last && sequence > *last) {
      const std::uint64_t gap = (sequence - *last) / step;
      lost += gap > 0 ? gap - 1U : 0U;
    } else if (last) {
      ++restarts;
    }
    last = sequence;
    ++received;
  }
  [[nodiscard]] double lossPercent() const {
    const std::uint64_t offered = received + lost;
    return offered > 0 ? 100.0 * static_cast<double>(lost) / static_cast<double>(offered) : 0.0;
  }
};

int record(const RecordOptions& o) {
  checkCommon(o.common);
  if (o.duration_s && !(*o.duration_s > 0.0 && *o.duration_s <= 1e6)) {
    throw UsageError("--duration: value " + funnelfc::sim::showNumber(*o.duration_s) +
                     " is not allowed (expected a duration in (0, 1e6] s)");
  }
  if (o.samples && *o.samples == 0) {
    throw UsageError("--samples: value 0 is not allowed (expected an integer >= 1)");
  }
  dds::GroundLink link(dds::GroundConfig{.domain_id = static_cast<std::uint32_t>(o.common.domain),
                                         .ns = o.common.ns,
                                         .profile_file = o.common.profile,
                                         .enclave = o.common.enclave.value_or(""),
                                         .telemetry = true,
                                         .status = true});

  // Written beside the target under its lock and renamed into place at the end (Ctrl-C ends a recording
  // normally); checked before anything is received.
  std::optional<funnelfc::output::StagedOutput> staged;
  try {
    staged.emplace(o.out, funnelfc::output::OutputKind::File,
                   o.force ? funnelfc::output::Replace::Allow : funnelfc::output::Replace::Refuse, "--out");
  } catch (const funnelfc::output::OutputError& e) {
    throw UsageError(e.what());
  }
  const std::filesystem::path& partial = staged->path();
  std::FILE* file = std::fopen(partial.c_str(), "wb");
  if (file == nullptr) {
    throw UsageError("--out: cannot create " + funnelfc::output::shown(partial) + " (" + std::strerror(errno) + ")");
  }
  const std::string header = funnelfc::sim::csvHeader();
  bool io_ok = true;
  int write_errno = 0;  // the first failure's reason
  auto note = [&](bool ok) {
    if (!ok && io_ok) {
      write_errno = errno;
    }
    io_ok = io_ok && ok;
  };
  note(std::fwrite(header.data(), 1, header.size(), file) == header.size());

  installSignalHandlers();
  const std::string topic = dds::telemetryTopic(o.common.ns);
  if (!o.quiet) {
    std::printf("funnel-telemetry: recording %s (domain %lld) to %s\n", topic.c_str(),
                static_cast<long long>(o.common.domain), o.out.c_str());
    std::fflush(stdout);
  }

  constexpr std::size_t kFlushAt = 1U << 20U;
  std::vector<char> buffer(kFlushAt + funnelfc::sim::kMaxCsvRowChars);
  std::size_t used = 0;
  auto flush = [&] {
    note(used == 0 || std::fwrite(buffer.data(), 1, used, file) == used);
    used = 0;
  };

  LossCounter loss;
  dds::TelemetrySample sample;
  dds::StatusSample status;
  std::optional<dds::StatusSample> last_status;
  const auto start = Clock::now();
  const auto end =
      o.duration_s ? start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(*o.duration_s))
                   : Clock::time_point::max();
  auto next_report = start + std::chrono::seconds(1);
  std::uint64_t received_at_report = 0;
  const auto done = [&] { return o.samples && loss.received >= *o.samples; };
  while (!g_interrupted.load() && !done()) {
    const auto now = Clock::now();
    if (now >= end) {
      break;
    }
    const auto wait = std::min<Clock::duration>(std::chrono::milliseconds(100), end - now);
    if (link.waitForTelemetry(wait)) {
      while (!done() && link.takeTelemetry(sample)) {
        loss.add(sample.sample_sequence, sample.decimation);
        const funnelfc::sim::RecordRow row{sample.snapshot, sample.truth};
        used += funnelfc::sim::formatCsvRow(row, buffer.data() + used, funnelfc::sim::kMaxCsvRowChars);
        if (used >= kFlushAt) {
          flush();
        }
      }
    }
    if (link.takeStatus(status)) {
      const bool changed = !last_status || last_status->report.mode != status.report.mode ||
                           last_status->report.running != status.report.running ||
                           last_status->report.failsafe_reason != status.report.failsafe_reason ||
                           last_status->commands_rejected != status.commands_rejected ||
                           last_status->commands_accepted != status.commands_accepted ||
                           last_status->last_failure_reason != status.last_failure_reason;
      if (changed && !o.quiet) {
        std::printf("funnel-telemetry: status: %s\n", describeStatus(status).c_str());
        if (last_status && status.commands_rejected != last_status->commands_rejected) {
          std::printf("funnel-telemetry: status: last rejection: %s\n", status.last_rejection_reason.c_str());
        }
        if (status.last_failure_reason != (last_status ? last_status->last_failure_reason : std::string())) {
          std::printf("funnel-telemetry: status: the vehicle failed: %s\n", status.last_failure_reason.c_str());
        }
      }
      last_status = status;
    }
    if (Clock::now() >= next_report) {
      const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
      if (!o.quiet) {
        std::printf("funnel-telemetry: %.0f s: %llu samples/s, received %llu, lost %llu (%.3f %%)\n", elapsed,
                    static_cast<unsigned long long>(loss.received - received_at_report),
                    static_cast<unsigned long long>(loss.received), static_cast<unsigned long long>(loss.lost),
                    loss.lossPercent());
        std::fflush(stdout);
      }
      received_at_report = loss.received;
      next_report += std::chrono::seconds(1);
    }
  }
  flush();
  note(std::fflush(file) == 0);
  note(std::fclose(file) == 0);
  if (loss.received == 0 || !io_ok) {
    // Nothing or a damaged file is not presented as a recording: the staged file goes, the target stays.
    if (!io_ok) {
      std::fprintf(stderr, "funnel-telemetry: %s: write error (%s); %s is unchanged\n",
                   funnelfc::output::shown(partial).c_str(), std::strerror(write_errno),
                   funnelfc::output::shown(staged->target()).c_str());
    } else {
      std::fprintf(stderr, "funnel-telemetry: no telemetry received on %s (domain %lld); nothing written\n",
                   topic.c_str(), static_cast<long long>(o.common.domain));
    }
    return kFailed;
  }
  try {
    staged->commit();
  } catch (const funnelfc::output::OutputError& e) {
    std::fprintf(stderr, "funnel-telemetry: %s\n", funnelfc::text::oneLine(e.what()).c_str());
    return kFailed;
  }
  std::printf("funnel-telemetry: received %llu, lost %llu (%.3f %%)\n", static_cast<unsigned long long>(loss.received),
              static_cast<unsigned long long>(loss.lost), loss.lossPercent());
  if (!o.quiet) {
    if (loss.restarts > 0) {
      std::printf("funnel-telemetry: the publisher restarted %llu times (sequence went back)\n",
                  static_cast<unsigned long long>(loss.restarts));
    }
    if (last_status) {
      std::printf("funnel-telemetry: vehicle: %s; publisher queue drops %llu\n", describeStatus(*last_status).c_str(),
                  static_cast<unsigned long long>(last_status->telemetry_queue_drops));
    }
    std::printf("funnel-telemetry: wrote %s\n", o.out.c_str());
  }
  return 0;
}

// command

struct CommandOptions {
  Common common;
  std::vector<std::string> words;
  double timeout_s = 5.0;
};

/// A number as written; nan and inf are numbers too (the vehicle judges them).
float parseNumber(const std::string& text, const char* field) {
  errno = 0;
  char* end = nullptr;
  const float v = std::strtof(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size()) {
    throw UsageError(std::string(field) + ": value \"" + printable(text) + "\" is not a number");
  }
  if (errno == ERANGE && std::isinf(v)) {  // underflow is a number: a subnormal or 0, which the vehicle judges
    throw UsageError(std::string(field) + ": value \"" + printable(text) +
                     "\" is not allowed (beyond float's range, |v| <= 3.4e38)");
  }
  return v;
}

dds::CommandRequest parseCommand(const std::vector<std::string>& words) {
  const char* kUsage = "expected arm, disarm, start, stop, setpoint X Y Z YAW or scenario PATH";
  if (words.empty()) {
    throw UsageError(std::string("command: missing (") + kUsage + ")");
  }
  const std::string& verb = words[0];
  dds::CommandRequest r;
  std::size_t arity = 1;
  if (verb == "arm") {
    r.kind = static_cast<std::uint32_t>(dds::CommandKind::Arm);
  } else if (verb == "disarm") {
    r.kind = static_cast<std::uint32_t>(dds::CommandKind::Disarm);
  } else if (verb == "start") {
    r.kind = static_cast<std::uint32_t>(dds::CommandKind::Start);
  } else if (verb == "stop") {
    r.kind = static_cast<std::uint32_t>(dds::CommandKind::Stop);
  } else if (verb == "setpoint") {
    r.kind = static_cast<std::uint32_t>(dds::CommandKind::SetSetpoint);
    arity = 5;
  } else if (verb == "scenario") {
    r.kind = static_cast<std::uint32_t>(dds::CommandKind::SetScenario);
    arity = 2;
  } else {
    throw UsageError("command: value \"" + printable(verb) + "\" is not allowed (" + kUsage + ")");
  }
  if (words.size() != arity) {
    const char* form = arity == 5 ? "setpoint X Y Z YAW" : arity == 2 ? "scenario PATH" : verb.c_str();
    throw UsageError("command " + verb + ": " + std::to_string(words.size() - 1) + " values given, " +
                     std::to_string(arity - 1) + " expected (" + form + ")");
  }
  if (verb == "setpoint") {
    r.position_m = {parseNumber(words[1], "setpoint X"), parseNumber(words[2], "setpoint Y"),
                    parseNumber(words[3], "setpoint Z")};
    r.yaw_rad = parseNumber(words[4], "setpoint YAW");
  } else if (verb == "scenario") {
    std::filesystem::path path = words[1];
    if (path.is_relative() && !path.empty()) {
      path = std::filesystem::absolute(path);  // the vehicle's working directory is not ours
    }
    r.scenario_path = path.string();
    if (r.scenario_path.size() > dds::kMaxScenarioPathChars) {
      throw UsageError("scenario: a path of " + std::to_string(r.scenario_path.size()) +
                       " characters is not allowed (expected at most 255)");
    }
  }
  return r;
}

int command(const CommandOptions& o) {
  checkCommon(o.common);
  if (!(o.timeout_s > 0.0 && o.timeout_s <= 60.0)) {
    throw UsageError("--timeout: value " + funnelfc::sim::showNumber(o.timeout_s) +
                     " is not allowed (expected (0, 60] s)");
  }
  dds::CommandRequest request = parseCommand(o.words);
  const auto kind = static_cast<dds::CommandKind>(request.kind);
  dds::GroundLink link(dds::GroundConfig{.domain_id = static_cast<std::uint32_t>(o.common.domain),
                                         .ns = o.common.ns,
                                         .profile_file = o.common.profile,
                                         .enclave = o.common.enclave.value_or(""),
                                         .telemetry = false,
                                         .status = true,
                                         .commands = true});
  const auto deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.timeout_s));
  const auto left = [&] { return std::max<Clock::duration>(deadline - Clock::now(), Clock::duration::zero()); };
  const std::string where = "on rt/" + o.common.ns + " (domain " + std::to_string(o.common.domain) + ")";
  dds::StatusSample before;
  if (!link.waitForStatus(before, left())) {
    std::fprintf(stderr, "funnel-telemetry: no vehicle status %s within %s s\n", where.c_str(),
                 funnelfc::sim::showNumber(o.timeout_s).c_str());
    return kFailed;
  }
  if (!link.waitForVehicle(left())) {
    std::fprintf(stderr, "funnel-telemetry: no vehicle command reader %s within %s s\n", where.c_str(),
                 funnelfc::sim::showNumber(o.timeout_s).c_str());
    return kFailed;
  }
  request.sequence = before.last_accepted_sequence + 1U;
  const std::string name = "command " + std::to_string(request.sequence) + " (" + dds::commandKindName(kind) + ")";
  if (!link.sendCommand(request)) {
    std::fprintf(stderr, "funnel-telemetry: %s: DDS refused the write\n", name.c_str());
    return kFailed;
  }
  dds::StatusSample now = before;
  // Every answer is one of: rejected (by the rules, or not applied by the vehicle, with its line), failed (the
  // vehicle's run ended with an error after taking it, with why), applied. A rejection or failure can come after
  // "accepted", so each status is checked for both before it counts as progress.
  const auto refused = [&](const dds::StatusSample& s) {
    if (s.commands_rejected > before.commands_rejected && s.last_rejected_sequence == request.sequence) {
      std::printf("funnel-telemetry: rejected: %s\n", s.last_rejection_reason.c_str());
      return true;
    }
    if (s.last_failed_sequence >= request.sequence && !s.last_failure_reason.empty()) {
      std::printf("funnel-telemetry: %s failed: %s\n", name.c_str(), s.last_failure_reason.c_str());
      return true;
    }
    return false;
  };
  bool accepted = false;
  while (link.waitForStatus(now, left())) {
    if (refused(now)) {
      return kFailed;
    }
    if (now.commands_accepted > before.commands_accepted && now.last_accepted_sequence >= request.sequence) {
      accepted = true;
      break;
    }
  }
  if (!accepted) {
    std::fprintf(stderr, "funnel-telemetry: %s: no answer %s within %s s\n", name.c_str(), where.c_str(),
                 funnelfc::sim::showNumber(o.timeout_s).c_str());
    return kFailed;
  }
  std::printf("funnel-telemetry: %s accepted\n", name.c_str());
  std::fflush(stdout);
  // Accepted means validated and queued; the vehicle reports when it has carried the command out.
  while (now.report.last_applied_sequence < request.sequence) {
    if (!link.waitForStatus(now, left())) {
      std::printf("funnel-telemetry: %s not yet applied after %s s\n", name.c_str(),
                  funnelfc::sim::showNumber(o.timeout_s).c_str());
      return 0;
    }
    if (refused(now)) {
      return kFailed;
    }
  }
  // A command the vehicle could not apply counts as carried out too, after its rejection: the status that
  // advances last_applied_sequence already holds that rejection (the publisher reads it when it writes).
  if (refused(now)) {
    return kFailed;
  }
  std::printf("funnel-telemetry: %s applied: %s\n", name.c_str(), describeStatus(now).c_str());
  link.waitForAcknowledgments(std::chrono::milliseconds(200));
  return 0;
}

}  // namespace

// Outside its try blocks only CLI11's setup and std::bad_alloc can throw; std::terminate's message ends those.
// NOLINTNEXTLINE(bugprone-exception-escape): see above
int main(int argc, char** argv) {
  CLI::App app{"funnel-telemetry: records funnelfc DDS telemetry to CSV and sends vehicle commands"};
  app.require_subcommand(1);
  RecordOptions rec;
  CLI::App* record_app = app.add_subcommand("record", "subscribe to telemetry and status, write CSV");
  record_app->add_option("--out", rec.out, "CSV file (the runner's telemetry.csv columns)")->required();
  record_app->add_option("--duration", rec.duration_s, "stop after this many seconds [s]");
  record_app->add_option("--samples", rec.samples, "stop after this many samples");
  record_app->add_flag("--quiet", rec.quiet, "print only the summary line");
  record_app->add_flag("--force", rec.force, "replace the file --out names (it is kept until the recording ends)");
  addCommon(record_app, rec.common);

  CommandOptions cmd;
  CLI::App* command_app = app.add_subcommand("command", "send one command and print the vehicle's answer");
  command_app->add_option("words", cmd.words, "arm | disarm | start | stop | setpoint X Y Z YAW | scenario PATH")
      ->required();
  command_app->add_option("--timeout", cmd.timeout_s, "how long to wait for the vehicle's answer [s] (default 5)");
  addCommon(command_app, cmd.common);

  funnelfc::apps::requireDecimalNumbers(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "funnel-telemetry: " << printable(e.what()) << " (see --help)\n";
    return kBadArguments;
  }
  try {
    return record_app->parsed() ? record(rec) : command(cmd);
  } catch (const UsageError& e) {
    std::cerr << "funnel-telemetry: " << printable(e.what()) << '\n';
    return kBadArguments;
  } catch (const dds::SecurityError& e) {  // refused security material or permissions: bad input, one line
    std::cerr << "funnel-telemetry: " << printable(e.what()) << '\n';
    return kBadArguments;
  } catch (const std::exception& e) {  // DDS setup failures
    std::cerr << "funnel-telemetry: " << printable(e.what()) << '\n';
    return kFailed;
  }
}
