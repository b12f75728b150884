#include "funnelfc/sim/runner.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include "funnelfc/hal/host/lockstep_board.hpp"
#include "funnelfc/hal/host/realtime_board.hpp"
#include "funnelfc/output/staged_output.hpp"
#include "funnelfc/sim/config_fingerprint.hpp"
#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/sim/mission.hpp"
#include "funnelfc/sim/recorder.hpp"
#include "funnelfc/sim/run_core.hpp"
#include "funnelfc/task/control_task.hpp"
#include "funnelfc/task/pacer.hpp"

namespace funnelfc::sim {
namespace {

using Clock = std::chrono::steady_clock;

std::array<float, 3> toFloat(const Eigen::Vector3d& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

std::string show(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

std::string startErrorLine(const Scenario& sc, const task::TaskConfig& cfg, task::TaskError error,
                           const control::ChainStartResult& start) {
  const std::string head = sc.source.string() + ": ";
  switch (error) {
    case task::TaskError::InvalidRate:
    case task::TaskError::InvalidDivider:
    case task::TaskError::InvalidConfig:
      return configCheckLine(sc.source.string(), task::validateConfig(cfg));
    case task::TaskError::SensorUnavailable:
    case task::TaskError::NonFiniteInput:
      return head + "field 'initial': the initial state is not finite (expected finite numbers)";
    case task::TaskError::InitialErrorOutsideFunnel: {
      const char* ch = kChannelNames[start.channel];
      const float delta0 = cfg.controller.gains[start.channel].funnel.delta0;
      if (start.result == control::StartResult::NonFiniteError) {
        return head + "channel " + ch + ": the initial error is not finite (expected a finite initial state)";
      }
      return head + "field 'gains." + ch + ".delta0': value " + show(delta0) +
             " is not allowed (expected > |e(0)| = " + show(std::fabs(start.error)) +
             "; raise it or set controller.widen_initial_funnel = true)";
    }
    case task::TaskError::InputOutOfRange: {
      const task::SensorLimits& l = cfg.sensor_limits;
      return head + "field 'initial': the initial state is beyond the failsafe limits (expected |position| <= " +
             show(l.max_position_m) + " m, |velocity| <= " + show(l.max_speed_m_s) +
             " m/s, |roll|, |pitch| <= " + show(l.max_tilt_rad) + " rad, |rates| <= " + show(l.max_rate_rad_s) +
             " rad/s; see [failsafe])";
    }
    case task::TaskError::AlignmentFailed:
      return head +
             "the estimator could not align at arming (expected a pose fix and an IMU sample at rest or in "
             "hover: |specific force| >= g/2)";
    case task::TaskError::NotDisarmed:
      return head + "the control task was not disarmed at arming (expected a disarmed task)";
    case task::TaskError::None:
    default:
      return head + "the control task did not start (task error " + std::to_string(static_cast<int>(error)) + ")";
  }
}

void writeJsonAtomically(const std::filesystem::path& path, const nlohmann::json& j) {
  std::filesystem::path tmp = path;
  tmp += ".partial";
  {
    std::ofstream out(tmp);
    out << j.dump(2) << '\n';
    if (!out) {
      throw RunError(tmp.string() + ": cannot write");
    }
  }
  std::filesystem::rename(tmp, path);
}

/// What the commands before the run decided (await mode).
struct PreRunCommands {
  std::uint32_t last_applied = 0;  ///< sequence of the last command carried out (the ARM)
  bool hold_until_start = false;   ///< armed by command: the mission starts with START
};

using detail::percentiles;
using detail::RunCore;
using detail::RunSink;
using detail::TaskSink;
static_assert(hal::TelemetrySink<TaskSink>);

/// One run's plant, environment, control task and metrics, shared by the lockstep and the real-time loop.
template <class Board>
class Session {
 public:
  /// @p commands: what came before the run (the ARM that started it, in await mode).
  /// @p truth: the record of the plant's truth that the board's TaskSink pairs with the task's snapshot; the
  /// session writes it before each step.
  Session(const Scenario& sc, const RunOptions& opt, const task::TaskConfig& cfg, Board& board, RunSink& sink,
          PlantTruth& truth, const PreRunCommands& commands)
      : sc_(sc), opt_(opt), cfg_(cfg), board_(board), sink_(sink), truth_(truth), recorder_(sink.recorder()),
        observer_(sink.observer()), task_(board), core_(sc, opt, cfg, configuredPeriodUs(task_, sc, cfg)),
        mission_(cfg.trajectory, !commands.hold_until_start), last_applied_(commands.last_applied) {}

  /// Samples the plant at @p now_us and arms the task.
  void arm(std::uint64_t now_us) {
    core_.sense(0.0, now_us, board_.motors().latest(), board_.sensors(), RunCore::SenseAt::Arming);
    if (!mission_.running()) {  // armed by command: hold the mission's starting point until START
      task_.setTrajectory(mission_.reference());
    }
    const task::TaskError armed = task_.arm();
    if (armed != task::TaskError::None) {
      throw RunError(startErrorLine(sc_, cfg_, armed, task_.startResult()));
    }
    if (recorder_ != nullptr && opt_.write_ulog) {
      FlightUlogInfo info = flightUlogInfo(cfg_, sc_.name, opt_.realtime ? "SITL real time" : "SITL");
      FlightLogHeader& header = info.replay.emplace();
      header.scenario = sc_.name;
      header.rate_hz = cfg_.rate_hz;
      header.position_divider = cfg_.position_divider;
      header.switching = switchingName(cfg_.controller.settings.switching);
      header.config_fingerprint = configFingerprint(cfg_);
      header.arming_sample = sampleFromPlant(core_.state(), now_us);
      if (cfg_.state_source == task::StateSource::Estimator) {
        header.arming_imu = task_.armingImu();
        header.arming_fix = task_.armingFix();
      }
      header.arming_time_us = task_.armedAtUs();
      recorder_->startUlog(std::move(info));
    }
  }

  /// Plant period @p k with a control step at clock time @p now_us.
  void controlPeriod(std::uint64_t k, std::uint64_t now_us) {
    const double t = core_.time(k);
    if (opt_.commands != nullptr) {
      applyCommands(now_us);
    }
    core_.sense(t, now_us, board_.motors().latest(), board_.sensors());
    // The truth only matters to what is published (the sinks' rows, the status's fault flags).
    const RotorArray rho = sink_.publishing() ? core_.efficiency(t) : RotorArray{1.0, 1.0, 1.0, 1.0};
    if (sink_.publishing()) {
      truth_ = core_.truth(t, rho);
    }
    RunCore::prepareSink(sink_, opt_.realtime ? detail::Pacing::Realtime : detail::Pacing::Lockstep);
    task_.step();  // publishes its snapshot through the board's TaskSink, paired with truth_
    core_.account(task_.snapshot(), t);
    if (observer_ != nullptr) {
      observer_->publishStatus(ground::makeStatusReport(task_.snapshot(), mission_.running(),
                                                        core_.faultFlags(t, rho, task_.mode()), last_applied_));
    }
    core_.stepPlant(board_.motors().latest(), t);
    core_.report(k);
  }

  /// Plant period @p k with no control step (a dropped tick): the last command stays held.
  void heldPeriod(std::uint64_t k) {
    core_.stepPlant(board_.motors().latest(), core_.time(k));
    core_.report(k);
  }

  RunMetrics finish() {
    RunMetrics m = core_.finish();
    m.loop = task_.loopStats();
    if (m.estimation) {
      m.estimation->rejected_fixes = task_.estimator().status().fixes_rejected;
      m.estimation->fused_fixes = task_.estimator().status().fixes_fused;
    }
    return m;
  }

  [[nodiscard]] std::uint64_t steps() const { return core_.steps(); }
  /// A DISARM command or RunOptions::stop ended the run.
  [[nodiscard]] bool ended() const { return ended_ || core_.stopRequested(); }
  [[nodiscard]] std::uint32_t periodUs() const { return core_.periodUs(); }

 private:
  /// Configures @p task with @p cfg (a refused configuration is a RunError) and returns its period.
  static std::uint32_t configuredPeriodUs(task::ControlTask<Board>& task, const Scenario& sc,
                                          const task::TaskConfig& cfg) {
    const task::TaskError configured = task.configure(cfg);
    if (configured != task::TaskError::None) {
      throw RunError(startErrorLine(sc, cfg, configured, {}));
    }
    return task.periodUs();
  }

  /// Carries out the commands taken from the command source before this period's step (the rules are the
  /// mission's, sim_host/mission). Every reference change goes through setTrajectory(), which starts new funnels.
  void applyCommands(std::uint64_t now_us) {
    const float t_s = static_cast<float>(now_us - task_.armedAtUs()) * 1e-6F;  // the next step's time_s
    if (mission_.advance(t_s)) {
      task_.setTrajectory(mission_.reference());
    }
    ground::Command c;
    while (opt_.commands->poll(c)) {
      switch (mission_.apply(c, t_s)) {
        case CommandEffect::ReferenceChanged:
          task_.setTrajectory(mission_.reference());
          break;
        case CommandEffect::NoChange:
          break;
        case CommandEffect::Disarm:
          task_.disarm();
          ended_ = true;
          break;
        case CommandEffect::NotApplied:
          opt_.commands->reportNotApplied(c.sequence, "command " + std::to_string(c.sequence) + " (" +
                                                          ground::commandKindName(c.kind) +
                                                          "): not applied (the run is armed already)");
          break;
        case CommandEffect::NonFinite:
          opt_.commands->reportNotApplied(c.sequence, "command " + std::to_string(c.sequence) +
                                                          " (SET_SETPOINT): not applied (the setpoint is not finite)");
          break;
      }
      last_applied_ = c.sequence;
    }
  }

  const Scenario& sc_;
  const RunOptions& opt_;
  const task::TaskConfig& cfg_;
  Board& board_;
  RunSink& sink_;
  PlantTruth& truth_;
  RunRecorder* recorder_;
  RunObserver* observer_;
  task::ControlTask<Board> task_;
  RunCore core_;
  Mission mission_;
  std::uint32_t last_applied_ = 0;
  bool ended_ = false;
};

RunMetrics runLockstep(const Scenario& sc, const RunOptions& opt, const task::TaskConfig& cfg, RunSink& sink,
                       const PreRunCommands& commands) {
  PlantTruth truth;
  TaskSink task_sink(sink, truth);
  hal::host::LockstepBoard<TaskSink> board(task_sink);
  Session<hal::host::LockstepBoard<TaskSink>> session(sc, opt, cfg, board, sink, truth, commands);
  board.clock().setUs(0);
  session.arm(0);
  for (std::uint64_t k = 0; k < session.steps() && !session.ended(); ++k) {
    const std::uint64_t now_us = k * session.periodUs();
    board.clock().setUs(now_us);
    session.controlPeriod(k, now_us);
  }
  return session.finish();
}

/// SCHED_FIFO and locked memory for the real-time loop, when permitted; undone on destruction.
class RealtimeEnvironment {
 public:
  RealtimeEnvironment() {
    sched_param param{};
    param.sched_priority = kPriority;
    const int fifo = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
    fifo_ = fifo == 0;
    notes_.push_back(fifo_ ? "SCHED_FIFO priority " + std::to_string(kPriority)
                           : std::string("SCHED_FIFO not permitted (") + std::strerror(fifo) +
                                 "): running with the default scheduler");
    // NOLINTNEXTLINE(cppcoreguidelines-prefer-member-initializer): after the scheduler call and its note, in order
    locked_ = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
    notes_.push_back(locked_ ? std::string("memory locked (mlockall)")
                             : std::string("mlockall not permitted (") + std::strerror(errno) +
                                   "): pages may fault during the run");
  }
  ~RealtimeEnvironment() {
    if (fifo_) {
      sched_param param{};
      pthread_setschedparam(pthread_self(), SCHED_OTHER, &param);
    }
    if (locked_) {
      munlockall();
    }
  }
  RealtimeEnvironment(const RealtimeEnvironment&) = delete;
  RealtimeEnvironment& operator=(const RealtimeEnvironment&) = delete;
  [[nodiscard]] bool fifo() const { return fifo_; }
  [[nodiscard]] bool locked() const { return locked_; }
  [[nodiscard]] const std::vector<std::string>& notes() const { return notes_; }

 private:
  static constexpr int kPriority = 80;
  bool fifo_ = false;
  bool locked_ = false;
  std::vector<std::string> notes_;
};

RunMetrics runRealtime(const Scenario& sc, const RunOptions& opt, const task::TaskConfig& cfg, RunSink& sink,
                       const PreRunCommands& commands) {
  PlantTruth truth;
  TaskSink task_sink(sink, truth);
  hal::host::RealtimeBoard<TaskSink> board(task_sink);
  Session<hal::host::RealtimeBoard<TaskSink>> session(sc, opt, cfg, board, sink, truth, commands);
  const std::uint64_t steps = session.steps();
  std::vector<std::uint64_t> wake_latency_ns;  // allocated before the loop starts
  std::vector<std::uint64_t> start_ns;
  wake_latency_ns.reserve(steps);
  start_ns.reserve(steps);

  const RealtimeEnvironment rt;
  const std::uint32_t period_ns = session.periodUs() * 1000U;
  const std::uint64_t t0 = board.clock().nowNs();
  session.arm(t0 / 1000U);
  task::Pacer pacer;
  pacer.start(t0, period_ns, opt.late_policy);
  std::uint64_t k = 0;
  while (k < steps && !session.ended()) {
    const std::uint64_t deadline = pacer.deadline();
    hal::host::MonotonicClock::sleepUntilNs(deadline);
    const std::uint64_t woke = board.clock().nowNs();
    wake_latency_ns.push_back(woke - deadline);
    const task::PacerTick tick = pacer.due(woke);
    for (std::uint32_t i = 0; i < tick.run && k < steps && !session.ended(); ++i, ++k) {
      const std::uint64_t now = board.clock().nowNs();
      start_ns.push_back(now);
      session.controlPeriod(k, now / 1000U);
    }
    for (std::uint32_t i = 0; i < tick.skipped && k < steps && !session.ended(); ++i, ++k) {
      session.heldPeriod(k);
    }
  }
  RunMetrics m = session.finish();
  RealtimeReport report;
  report.late_policy = opt.late_policy == task::LatePolicy::Skip ? "skip" : "catch-up";
  report.sched_fifo = rt.fifo();
  report.memory_locked = rt.locked();
  report.notes = rt.notes();
  report.skipped_periods = pacer.skippedTotal();
  report.wake_latency_us = percentiles(wake_latency_ns);
  std::vector<std::uint64_t> jitter_ns;
  jitter_ns.reserve(start_ns.size());
  for (std::size_t i = 1; i < start_ns.size(); ++i) {
    const std::uint64_t interval = start_ns[i] - start_ns[i - 1];
    jitter_ns.push_back(interval > period_ns ? interval - period_ns : period_ns - interval);
  }
  report.period_jitter_us = percentiles(jitter_ns);
  m.realtime = report;
  return m;
}

RunMetrics runLoop(const Scenario& sc, const RunOptions& opt, const task::TaskConfig& cfg, RunSink& sink,
                   const PreRunCommands& commands) {
  if (opt.remote_task != nullptr) {
    return opt.remote_task->fly(sc, opt, cfg, sink);
  }
  return opt.realtime ? runRealtime(sc, opt, cfg, sink, commands) : runLockstep(sc, opt, cfg, sink, commands);
}

/// Await mode: publishes a disarmed status and carries out commands until ARM. SET_SCENARIO replaces
/// @p scenario (a file that does not load is reported as not applied, with the loader's line); DISARM changes
/// nothing; START, STOP and SET_SETPOINT are refused by the rules while disarmed.
PreRunCommands awaitArm(CommandSource& commands, RunObserver* observer, const RunOptions& opt, Scenario& scenario) {
  PreRunCommands pre;
  pre.hold_until_start = true;
  const auto begin = Clock::now();
  ground::StatusReport idle{};
  idle.mode = hal::TaskMode::Disarmed;
  for (;;) {
    ground::Command c;
    bool armed = false;
    while (!armed && commands.poll(c)) {
      if (c.kind == ground::CommandKind::Arm) {
        armed = true;
      } else if (c.kind == ground::CommandKind::SetScenario) {
        try {
          scenario = loadScenario(std::filesystem::path(std::string(c.scenarioPath())));
        } catch (const ConfigError& e) {
          commands.reportNotApplied(c.sequence,
                                    "command " + std::to_string(c.sequence) + " (SET_SCENARIO): " + e.what());
        }
      } else if (c.kind != ground::CommandKind::Disarm) {
        commands.reportNotApplied(c.sequence, "command " + std::to_string(c.sequence) + " (" +
                                                  ground::commandKindName(c.kind) + "): not applied (disarmed)");
      }
      pre.last_applied = c.sequence;
    }
    if (armed) {
      return pre;
    }
    idle.last_applied_sequence = pre.last_applied;
    if (observer != nullptr) {
      observer->publishStatus(idle);
    }
    const double waited_s = std::chrono::duration<double>(Clock::now() - begin).count();
    if (opt.stop != nullptr && opt.stop->load(std::memory_order_relaxed)) {
      throw RunInterrupted("interrupted while waiting for ARM; nothing was flown");
    }
    if (opt.await_timeout_s > 0.0 && waited_s >= opt.await_timeout_s) {
      throw RunError("--await-timeout: no ARM command within " + show(opt.await_timeout_s) + " s");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

RunResult runStaged(const Scenario& sc, const RunOptions& opt) {
  // The scenario flown: a SET_SCENARIO before ARM may replace the one given.
  std::optional<Scenario> replaced;
  PreRunCommands pre;
  if (opt.await_arm) {
    Scenario loaded = sc;
    pre = awaitArm(*opt.commands, opt.observer, opt, loaded);
    replaced = std::move(loaded);
  }
  const Scenario& flown = replaced ? *replaced : sc;
  const Scenario* scenario = &flown;
  Scenario adjusted;
  if (opt.duration_s) {
    adjusted = flown;
    adjusted.duration_s = *opt.duration_s;
    scenario = &adjusted;
  }
  task::TaskConfig cfg = effectiveConfig(flown, opt);
  const auto t0 = Clock::now();
  RunResult result;
  std::unique_ptr<RunRecorder> recorder;  // on the heap: its queue is megabytes
  if (!opt.out_dir.empty()) {
    try {
      recorder = std::make_unique<RunRecorder>(opt.out_dir, opt.write_csv);
    } catch (const std::runtime_error& e) {
      throw RunError(e.what());
    }
  }
  RunSink sink(recorder.get(), opt.observer);
  result.metrics = runLoop(*scenario, opt, cfg, sink, pre);
  const bool interrupted = result.metrics.ended == RunEnd::Interrupted;
  if (recorder) {
    if (!recorder->close()) {
      throw RunError(opt.out_dir.string() + ": writing telemetry.csv or flight.ulg failed (" + recorder->failure() +
                     ")");
    }
    result.csv_rows = recorder->rows();
  }
  RunMetrics& m = result.metrics;
  m.wall_time_s = std::chrono::duration<double>(Clock::now() - t0).count();
  m.realtime_factor = m.wall_time_s > 0.0 ? m.duration_s / m.wall_time_s : 0.0;
  m.scenario = flown.name;
  m.switching = switchingName(cfg.controller.settings.switching);
  m.scheduled_duration_s = scenario->duration_s;
  m.position_divider = cfg.position_divider;
  m.control_rate_hz = cfg.rate_hz;
  if (!opt.out_dir.empty()) {
    writeJsonAtomically(opt.out_dir / "metrics.json", m.toJson());
  }
  if (interrupted) {
    throw RunInterrupted(
        "interrupted at t = " + show(m.duration_s) + " s of " + show(scenario->duration_s) + " s" +
        (opt.out_dir.empty() ? std::string() : "; the partial run is in " + output::shown(opt.out_dir)));
  }
  return result;
}

}  // namespace

void setConfigOverrides(RunOptions& options, const std::string& switching, std::optional<std::uint32_t> rate_hz,
                        std::optional<std::uint32_t> position_divider) {
  if (!switching.empty()) {
    options.switching = parseSwitching(switching, "--switching");
  }
  if (rate_hz) {
    if (const task::ConfigCheck check = task::checkRate(*rate_hz); !check.ok()) {
      throw ConfigError("--rate-hz: " + configCheckText(check));
    }
  }
  if (position_divider) {
    if (const task::ConfigCheck check = task::checkDivider(*position_divider); !check.ok()) {
      throw ConfigError("--position-divider: " + configCheckText(check));
    }
  }
  options.rate_hz = rate_hz;
  options.position_divider = position_divider;
}

task::TaskConfig effectiveConfig(const Scenario& sc, const RunOptions& opt) {
  task::TaskConfig cfg = sc.task;
  if (opt.switching) {
    cfg.controller.settings.switching = *opt.switching;
  }
  if (opt.rate_hz) {
    cfg.rate_hz = *opt.rate_hz;
  }
  if (opt.position_divider) {
    cfg.position_divider = *opt.position_divider;
  }
  return cfg;
}

hal::SensorSnapshot sampleFromPlant(const PlantState& state, std::uint64_t timestamp_us) {
  hal::SensorSnapshot s{};
  s.timestamp_us = timestamp_us;
  s.position_m = toFloat(state.position);
  s.velocity_m_s = toFloat(state.velocity);
  s.attitude_rad = toFloat(state.attitude);
  s.attitude_rate_rad_s = toFloat(state.attitude_rate);
  return s;
}

RunResult runScenario(const Scenario& sc, const RunOptions& opt) {
  if (opt.await_arm && opt.commands == nullptr) {
    throw RunError("--await-arm: needs --dds (the ARM command arrives on DDS)");
  }
  if (opt.remote_task != nullptr) {
    opt.remote_task->checkOptions(opt);
  }
  // The run folder is written as <out_dir>.partial under a lock and renamed into place when complete: a refused,
  // failed or interrupted run leaves the old results as they were.
  std::optional<output::StagedOutput> folder;
  if (!opt.out_dir.empty()) {
    try {
      folder.emplace(opt.out_dir, output::OutputKind::Folder,
                     opt.replace_output ? output::Replace::Allow : output::Replace::Refuse, "--out");
    } catch (const output::OutputError& e) {
      throw RunError(e.what());
    }
  }
  RunOptions staged = opt;  // the loops write into the staging folder
  if (folder) {
    staged.out_dir = folder->path();
  }
  // The ground hears of a failure too: status answers its commands as failed, with this line.
  auto tellGround = [&](const char* what) {
    if (opt.commands != nullptr) {
      opt.commands->reportFailure(what);
    }
  };
  try {
    RunResult result = runStaged(sc, staged);
    if (folder) {
      folder->commit();
    }
    return result;
  } catch (const RunInterrupted& e) {
    if (folder) {
      folder->keepPartial();
    }
    tellGround(e.what());
    throw;
  } catch (const output::OutputError& e) {
    tellGround(e.what());
    throw RunError(e.what());
  } catch (const std::exception& e) {
    tellGround(e.what());
    throw;
  }
}

}  // namespace funnelfc::sim
