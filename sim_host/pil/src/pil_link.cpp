#include "funnelfc/pil/pil_link.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <system_error>
#include <thread>
#include <vector>

#include "funnelfc/text/printable.hpp"

namespace funnelfc::pil {
namespace {

using SteadyClock = std::chrono::steady_clock;

constexpr std::size_t kMaxQemuOutput = 4096;    // QEMU's stderr kept for messages [bytes]
constexpr std::size_t kStartupTextBytes = 256;  // what a non-PIL image printed, for the message [bytes]
constexpr auto kTerminateGrace = std::chrono::milliseconds(1000);
constexpr auto kExitNoticeWait = std::chrono::milliseconds(500);  // for QEMU's exit status after a hang-up
constexpr std::uint16_t kElfMachineArm = 40;
/// Once an answer has begun: wait this long per byte still missing before reading again, at most kGatherMax.
/// QEMU sends a UART byte every few µs; reading after each costs a wake-up of this thread per byte.
constexpr auto kGatherPerByte = std::chrono::microseconds(4);
constexpr auto kGatherMax = std::chrono::microseconds(1000);

std::string errnoText(int error) { return std::strerror(error); }

/// Milliseconds until @p deadline for poll(2), rounded up; 0 when it has passed.
int pollMs(SteadyClock::time_point deadline) {
  const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - SteadyClock::now()).count();
  return left <= 0 ? 0 : static_cast<int>(std::min<long long>(left, 60'000));
}

void checkImage(const std::filesystem::path& image) {
  std::error_code ec;
  if (image.empty() || !std::filesystem::is_regular_file(image, ec)) {
    throw std::runtime_error("PIL image " + image.string() +
                             ": no such file (build it: cmake --build --preset fw-<board>)");
  }
  std::ifstream in(image, std::ios::binary);
  std::array<unsigned char, 20> head{};
  in.read(reinterpret_cast<char*>(head.data()), head.size());
  if (!in || head[0] != 0x7F || head[1] != 'E' || head[2] != 'L' || head[3] != 'F') {
    throw std::runtime_error("PIL image " + image.string() + ": not an ELF file");
  }
  const auto machine = static_cast<std::uint16_t>(head[18] | (head[19] << 8));
  if (head[4] != 1 || head[5] != 1 || machine != kElfMachineArm) {
    throw std::runtime_error("PIL image " + image.string() +
                             ": not a 32-bit little-endian ARM ELF file (expected a Cortex-M -pil image)");
  }
}

/// The QEMU executable: @p name itself when it names a path, else the first match on PATH.
std::string findQemu(const std::string& name) {
  const std::string missing = "QEMU '" + name + "' not found (install qemu-system-arm: tools/setup.sh)";
  if (name.empty()) {
    throw std::runtime_error(missing);
  }
  if (name.find('/') != std::string::npos) {
    if (::access(name.c_str(), X_OK) != 0) {
      throw std::runtime_error(missing);
    }
    return name;
  }
  const char* path = std::getenv("PATH");
  std::string dirs = path != nullptr ? path : "/usr/local/bin:/usr/bin:/bin";
  std::size_t begin = 0;
  while (begin <= dirs.size()) {
    const std::size_t end = std::min(dirs.find(':', begin), dirs.size());
    const std::string dir = dirs.substr(begin, end - begin);
    std::string candidate = (dir.empty() ? std::string(".") : dir) + "/" + name;
    if (::access(candidate.c_str(), X_OK) == 0) {
      return candidate;
    }
    begin = end + 1;
  }
  throw std::runtime_error(missing);
}

/// A fresh private directory for the socket: under the temp dir when its path is short and plain enough for a
/// UNIX socket address and QEMU's option syntax, else under /tmp.
std::filesystem::path makeTempDir() {
  std::error_code ec;
  std::string base = std::filesystem::temp_directory_path(ec).string();
  if (ec || base.size() > 60 || base.find(',') != std::string::npos) {
    base = "/tmp";
  }
  std::string pattern = base + "/funnelfc-pil-XXXXXX";
  std::vector<char> buffer(pattern.begin(), pattern.end());
  buffer.push_back('\0');
  if (::mkdtemp(buffer.data()) == nullptr) {
    throw std::runtime_error("PIL: cannot create a temp dir under " + base + " (" + errnoText(errno) + ")");
  }
  return buffer.data();
}

std::FILE* openCapture(const std::filesystem::path& path) {
  if (path.empty()) {
    return nullptr;
  }
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) {
    throw std::runtime_error("PIL capture " + path.string() + ": cannot write (" + errnoText(errno) + ")");
  }
  return f;
}

void closeFd(int& fd) {
  if (fd >= 0) {
    ::close(fd);
    fd = -1;
  }
}

}  // namespace

const char* transportName(PilTransport transport) { return transport == PilTransport::Uart ? "uart" : "semihosting"; }

PilLink::PilLink(PilOptions options) : options_(std::move(options)) {
  try {
    start();
  } catch (...) {
    stop();
    throw;
  }
}

PilLink::~PilLink() { stop(); }

void PilLink::start() {
  checkImage(options_.image);
  const std::string qemu = findQemu(options_.qemu);
  capture_to_ = openCapture(options_.capture_to_firmware);
  capture_from_ = openCapture(options_.capture_from_firmware);
  const TimePoint deadline = SteadyClock::now() + options_.timeout;
  if (options_.transport == PilTransport::Uart) {
    connectUart(qemu, deadline);
  } else {
    connectConsole(qemu);
  }

  // The hello: the image's link is up. What else it printed (a non-PIL image's text) goes into the message.
  auto printed = [this] {
    const std::string first_line = startup_text_.substr(0, startup_text_.find_first_of("\r\n"));
    return first_line.empty() ? std::string() : "; it printed: " + text::printable(first_line);
  };
  bool motor = false;
  bool telemetry = false;
  bool hello = false;
  while (!(motor && telemetry && hello)) {
    const Wait w = nextFrame(deadline);
    if (w == Wait::Closed) {
      throw std::runtime_error("PIL image " + options_.image.string() + ": " + qemuGoneLine() + printed());
    }
    if (w == Wait::Timeout) {
      throw std::runtime_error("PIL image " + options_.image.string() + ": no hello from the firmware within " +
                               std::to_string(options_.timeout.count()) + " ms (is it a -pil image?)" + printed());
    }
    const protocol::FrameInfo& info = decoder_.frame();
    motor = motor || (info.sequence == 0 && info.type == protocol::FrameType::Motor);
    telemetry = telemetry || (info.sequence == 0 && info.type == protocol::FrameType::Telemetry);
    if (const std::optional<protocol::HelloFrame> h = decoder_.helloFrame(); h && info.sequence == 0) {
      if (const char* unknown = protocol::unknownEnumerator(*h)) {
        throw std::runtime_error("PIL image " + options_.image.string() + ": its hello has an unknown " + unknown +
                                 " (" + std::to_string(h->state_source) + "; an image of another protocol?)");
      }
      hello_ = *h;
      hello = true;
    }
  }
  started_ = true;
  decoder_ = protocol::FrameDecoder(protocol::kHostReceiver);  // counters from the first exchange on
}

void PilLink::connectUart(const std::string& qemu, TimePoint deadline) {
  dir_ = makeTempDir();
  const std::string socket_path = (dir_ / "serial.sock").string();
  int listener = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  if (listener < 0 || socket_path.size() >= sizeof(address.sun_path)) {
    closeFd(listener);
    throw std::runtime_error("PIL: cannot make a UNIX socket at " + socket_path);
  }
  std::memcpy(address.sun_path, socket_path.c_str(), socket_path.size() + 1);
  if (::bind(listener, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0 ||
      ::listen(listener, 1) != 0) {
    const int error = errno;
    closeFd(listener);
    throw std::runtime_error("PIL: cannot listen on " + socket_path + " (" + errnoText(error) + ")");
  }
  try {
    startQemu(qemu, {"-serial", "unix:" + socket_path, "-semihosting-config", "enable=on,target=native"}, -1);
    acceptConnection(listener, deadline);
  } catch (...) {
    closeFd(listener);
    throw;
  }
  closeFd(listener);
}

void PilLink::connectConsole(const std::string& qemu) {
  std::array<int, 2> pair{-1, -1};
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, pair.data()) != 0) {
    throw std::runtime_error("PIL: cannot make a socket pair (" + errnoText(errno) + ")");
  }
  socket_ = pair[0];
  ::fcntl(socket_, F_SETFL, O_NONBLOCK);
  std::string config = "enable=on,target=native,arg=";
  config.append(protocol::kSemihostingTransportArg);  // the image reads it to choose the console
  try {
    startQemu(qemu, {"-serial", "null", "-semihosting-config", config}, pair[1]);
  } catch (...) {
    closeFd(pair[1]);
    throw;
  }
  closeFd(pair[1]);
}

void PilLink::startQemu(const std::string& qemu_path, const std::vector<std::string>& link_args, int console) {
  std::vector<std::string> args = {qemu_path, "-M", options_.machine, "-nographic", "-monitor", "none"};
  args.insert(args.end(), link_args.begin(), link_args.end());
  args.insert(args.end(), {"-kernel", options_.image.string()});
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (const std::string& a : args) {
    argv.push_back(const_cast<char*>(a.c_str()));  // NOLINT(cppcoreguidelines-pro-type-const-cast): execv's argv
  }
  argv.push_back(nullptr);

  std::array<int, 2> output{-1, -1};
  std::array<int, 2> exec_error{-1, -1};
  if (::pipe2(output.data(), O_CLOEXEC) != 0 || ::pipe2(exec_error.data(), O_CLOEXEC) != 0) {
    const int error = errno;
    for (int& fd : output) {
      closeFd(fd);
    }
    throw std::runtime_error("PIL: cannot make a pipe (" + errnoText(error) + ")");
  }
  const int devnull = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  const pid_t parent = ::getpid();
  const int pin_cpu = options_.qemu_on_one_cpu ? ::sched_getcpu() : -1;
  const pid_t pid = ::fork();
  if (pid == 0) {
    // Child: only async-signal-safe calls. QEMU dies with this thread of the host, so a crashed test leaves none.
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) {
      ::_exit(127);
    }
    if (pin_cpu >= 0) {
      cpu_set_t cpus;
      CPU_ZERO(&cpus);
      CPU_SET(pin_cpu, &cpus);
      (void)::sched_setaffinity(0, sizeof cpus, &cpus);
    }
    // The semihosting console is QEMU's stdin and stdout: the socket pair's far end. Else no stdin.
    if (console >= 0) {
      ::dup2(console, 0);
      ::dup2(console, 1);
    } else {
      if (devnull >= 0) {
        ::dup2(devnull, 0);
      }
      ::dup2(output[1], 1);
    }
    ::dup2(output[1], 2);
    ::execv(argv[0], argv.data());
    const int error = errno;
    [[maybe_unused]] const ssize_t n = ::write(exec_error[1], &error, sizeof error);
    ::_exit(127);
  }
  const int fork_error = errno;
  if (devnull >= 0) {
    ::close(devnull);
  }
  closeFd(output[1]);
  closeFd(exec_error[1]);
  if (pid < 0) {
    closeFd(output[0]);
    closeFd(exec_error[0]);
    throw std::runtime_error("PIL: cannot start QEMU (" + errnoText(fork_error) + ")");
  }
  pid_ = pid;
  stderr_pipe_ = output[0];
  ::fcntl(stderr_pipe_, F_SETFL, O_NONBLOCK);
  int error = 0;
  ssize_t n = 0;
  do {
    n = ::read(exec_error[0], &error, sizeof error);
  } while (n < 0 && errno == EINTR);
  closeFd(exec_error[0]);
  if (n == static_cast<ssize_t>(sizeof error)) {
    throw std::runtime_error("PIL: cannot run QEMU " + qemu_path + " (" + errnoText(error) + ")");
  }
}

void PilLink::acceptConnection(int listener, TimePoint deadline) {
  for (;;) {
    std::array<pollfd, 2> fds = {pollfd{listener, POLLIN, 0}, pollfd{stderr_pipe_, POLLIN, 0}};
    const int ready = ::poll(fds.data(), stderr_pipe_ >= 0 ? 2 : 1, pollMs(deadline));
    if (ready < 0 && errno != EINTR) {
      throw std::runtime_error("PIL: poll failed (" + errnoText(errno) + ")");
    }
    if (ready > 0 && (fds[0].revents & POLLIN) != 0) {
      socket_ = ::accept4(listener, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK);
      if (socket_ >= 0) {
        return;
      }
    }
    if (ready > 0 && fds[1].revents != 0) {
      drainQemuStderr();
    }
    if (qemuExited()) {
      throw std::runtime_error("PIL image " + options_.image.string() + ": " + qemuGoneLine());
    }
    if (SteadyClock::now() >= deadline) {
      throw std::runtime_error("PIL: QEMU did not connect to its serial port within " +
                               std::to_string(options_.timeout.count()) + " ms");
    }
  }
}

bool PilLink::exchange(const protocol::SensorFrame& frame, Answer& out) {
  return exchangeWithSequence(frame, sequence_ + 1U, out);
}

bool PilLink::exchange(const protocol::RawSensorFrame& frame, Answer& out) {
  return exchangeWithSequence(frame, sequence_ + 1U, out);
}

bool PilLink::exchangeWithSequence(const protocol::SensorFrame& frame, std::uint32_t sequence, Answer& out) {
  return exchangeEncoded(protocol::encode(frame, sequence, tx_), sequence, out);
}

bool PilLink::exchangeWithSequence(const protocol::RawSensorFrame& frame, std::uint32_t sequence, Answer& out) {
  return exchangeEncoded(protocol::encode(frame, sequence, tx_), sequence, out);
}

bool PilLink::exchangeEncoded(std::size_t n, std::uint32_t sequence, Answer& out) {
  const TimePoint begin = SteadyClock::now();
  const TimePoint deadline = begin + options_.timeout;
  if (!sendAll(std::span{tx_}.first(n), deadline)) {
    return false;
  }
  awaited_bytes_ = protocol::kMotorFrameBytes + protocol::kTelemetryFrameBytes;
  const bool answered = awaitPair(false, sequence, deadline, out, "exchange");
  awaited_bytes_ = 0;
  if (!answered) {
    return false;
  }
  last_round_trip_ = SteadyClock::now() - begin;
  sequence_ = sequence;
  return true;
}

bool PilLink::sendRaw(std::span<const std::uint8_t> bytes) {
  return sendAll(bytes, SteadyClock::now() + options_.timeout);
}

bool PilLink::waitUnsolicited(Answer& out, std::chrono::milliseconds timeout) {
  awaited_bytes_ = 0;
  return awaitPair(true, 0, SteadyClock::now() + timeout, out, "unsolicited frame");
}

const protocol::DecoderCounters& PilLink::hostCounters() const { return decoder_.counters(); }
std::uint32_t PilLink::lastSequence() const { return sequence_; }
const std::string& PilLink::error() const { return error_; }

bool PilLink::sendAll(std::span<const std::uint8_t> bytes, TimePoint deadline) {
  if (socket_ < 0) {
    fail("PIL: not connected");
    return false;
  }
  std::size_t sent = 0;
  while (sent < bytes.size()) {
    const ssize_t n = ::send(socket_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      sent += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) {
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) {
      fail(qemuGoneLine());
      return false;
    }
    pollfd fd{socket_, POLLOUT, 0};
    if (::poll(&fd, 1, pollMs(deadline)) == 0 && SteadyClock::now() >= deadline) {
      fail("PIL: the firmware's link took no bytes for " + std::to_string(options_.timeout.count()) + " ms");
      return false;
    }
  }
  if (capture_to_ != nullptr) {
    std::fwrite(bytes.data(), 1, bytes.size(), capture_to_);
  }
  return true;
}

PilLink::Wait PilLink::nextFrame(TimePoint deadline) {
  for (;;) {
    while (rx_begin_ < rx_end_) {
      std::span<const std::uint8_t> rest(rx_.data() + rx_begin_, rx_end_ - rx_begin_);
      const bool delivered = decoder_.push(rest);
      rx_begin_ = rx_end_ - rest.size();
      if (delivered) {
        return Wait::Frame;
      }
    }
    rx_begin_ = 0;
    rx_end_ = 0;
    if (socket_ < 0) {
      return Wait::Closed;
    }
    std::array<pollfd, 2> fds = {pollfd{socket_, POLLIN, 0}, pollfd{stderr_pipe_, POLLIN, 0}};
    const int ready = ::poll(fds.data(), stderr_pipe_ >= 0 ? 2 : 1, pollMs(deadline));
    if (ready < 0 && errno != EINTR) {
      return Wait::Closed;
    }
    if (ready > 0 && fds[1].revents != 0) {
      drainQemuStderr();
    }
    if (ready > 0 && fds[0].revents != 0) {
      const ssize_t n = ::recv(socket_, rx_.data(), rx_.size(), MSG_DONTWAIT);
      if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
        return Wait::Closed;
      }
      if (n > 0) {
        rx_end_ = static_cast<std::size_t>(n);
        if (awaited_bytes_ > 0 && options_.transport == PilTransport::Uart) {
          // The rest of the answer arrives byte by byte: let it gather instead of waking for each one.
          awaited_bytes_ -= std::min(awaited_bytes_, rx_end_);
          std::this_thread::sleep_for(std::min(kGatherPerByte * static_cast<long>(awaited_bytes_), kGatherMax));
        }
        if (!started_ && startup_text_.size() < kStartupTextBytes) {
          startup_text_.append(reinterpret_cast<const char*>(rx_.data()), std::min(rx_end_, kStartupTextBytes));
        }
        if (capture_from_ != nullptr) {
          std::fwrite(rx_.data(), 1, rx_end_, capture_from_);
        }
        continue;
      }
    }
    if (ready == 0 && SteadyClock::now() >= deadline) {
      return Wait::Timeout;
    }
  }
}

bool PilLink::awaitPair(bool any_sequence, std::uint32_t sequence, TimePoint deadline, Answer& out, const char* what) {
  const TimePoint started = SteadyClock::now();
  // What is awaited, for a message: "exchange 12", or "unsolicited frame" (no sequence awaited).
  const std::string label = any_sequence ? std::string(what) : std::string(what) + " " + std::to_string(sequence);
  bool motor = false;
  bool telemetry = false;
  for (;;) {
    const Wait w = nextFrame(deadline);
    if (w == Wait::Closed) {
      fail(label + ": " + qemuGoneLine());
      return false;
    }
    if (w == Wait::Timeout) {
      const std::string got = motor       ? "a MOTOR frame but no TELEMETRY frame"
                              : telemetry ? "a TELEMETRY frame but no MOTOR frame"
                                          : "no answer";
      const auto waited = std::chrono::duration_cast<std::chrono::milliseconds>(SteadyClock::now() - started);
      fail(label + ": " + got + " from the firmware within " + std::to_string(waited.count()) + " ms");
      return false;
    }
    const protocol::FrameInfo& info = decoder_.frame();
    if (any_sequence && (motor || telemetry) && info.sequence != out.sequence) {
      motor = false;  // a new pair began: the half seen belonged to another
      telemetry = false;
    }
    if (!any_sequence && info.sequence != sequence) {
      continue;  // stale or repeated: counted by the decoder, skipped
    }
    out.sequence = info.sequence;
    if (info.type == protocol::FrameType::Motor) {
      out.motor = *decoder_.motorFrame();
      motor = true;
    } else if (info.type == protocol::FrameType::Telemetry) {
      out.telemetry = *decoder_.telemetryFrame();
      telemetry = true;
    }
    // The decoder checks the framing, the receiver the meaning: a value outside its enumeration is no answer.
    const char* unknown = info.type == protocol::FrameType::Motor       ? protocol::unknownEnumerator(out.motor)
                          : info.type == protocol::FrameType::Telemetry ? protocol::unknownEnumerator(out.telemetry)
                                                                        : nullptr;
    if (unknown != nullptr) {
      fail(label + ": the firmware's " + (info.type == protocol::FrameType::Motor ? "MOTOR" : "TELEMETRY") +
           " frame holds a " + unknown + " outside its enumeration");
      return false;
    }
    if (motor && telemetry) {
      return true;
    }
  }
}

void PilLink::drainQemuStderr() {
  if (stderr_pipe_ < 0) {
    return;
  }
  std::array<char, 1024> buffer{};
  for (;;) {
    const ssize_t n = ::read(stderr_pipe_, buffer.data(), buffer.size());
    if (n > 0) {
      qemu_output_.append(buffer.data(), static_cast<std::size_t>(n));
      if (qemu_output_.size() > kMaxQemuOutput) {
        qemu_output_.erase(0, qemu_output_.size() - kMaxQemuOutput);
      }
      continue;
    }
    if (n == 0) {
      closeFd(stderr_pipe_);  // QEMU has exited (or closed its stderr)
    }
    return;
  }
}

bool PilLink::qemuExited() {
  if (exit_status_ != -1) {
    return true;
  }
  if (pid_ <= 0) {
    return false;
  }
  int status = 0;
  if (::waitpid(pid_, &status, WNOHANG) == pid_) {
    exit_status_ = status;
    return true;
  }
  return false;
}

std::string PilLink::qemuGoneLine() {
  const TimePoint until = SteadyClock::now() + kExitNoticeWait;
  while (!qemuExited() && SteadyClock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  drainQemuStderr();
  // QEMU's own message: its last error line ("qemu-system-arm: ..."), else the last line it printed.
  std::string said;
  const std::string prefix = std::filesystem::path(options_.qemu).filename().string() + ":";
  std::size_t begin = 0;
  while (begin < qemu_output_.size()) {
    std::size_t end = qemu_output_.find('\n', begin);
    end = end == std::string::npos ? qemu_output_.size() : end;
    std::string line = qemu_output_.substr(begin, end - begin);
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) {
      line.pop_back();
    }
    if (!line.empty() && (said.empty() || line.starts_with(prefix) || !said.starts_with(prefix))) {
      said = line;
    }
    begin = end + 1;
  }
  said = text::printable(said);
  std::string line;
  if (exit_status_ == -1) {
    line = "QEMU closed the link to the firmware";
  } else if (WIFEXITED(exit_status_)) {
    line = "QEMU exited with status " + std::to_string(WEXITSTATUS(exit_status_));
  } else if (WIFSIGNALED(exit_status_)) {
    line = "QEMU was killed by signal " + std::to_string(WTERMSIG(exit_status_));
  } else {
    line = "QEMU is gone";
  }
  return said.empty() ? line : line + ": " + said;
}

void PilLink::fail(std::string line) { error_ = std::move(line); }

void PilLink::stop() noexcept {
  closeFd(socket_);
  if (pid_ > 0 && !qemuExited()) {
    ::kill(pid_, SIGTERM);
    const TimePoint until = SteadyClock::now() + kTerminateGrace;
    while (!qemuExited() && SteadyClock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    if (!qemuExited()) {
      ::kill(pid_, SIGKILL);
      int status = 0;
      if (::waitpid(pid_, &status, 0) == pid_) {
        exit_status_ = status;
      }
    }
  }
  pid_ = -1;
  closeFd(stderr_pipe_);
  for (std::FILE** f : {&capture_to_, &capture_from_}) {
    if (*f != nullptr) {
      std::fclose(*f);
      *f = nullptr;
    }
  }
  if (!dir_.empty()) {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
    dir_.clear();
  }
}

}  // namespace funnelfc::pil
