#pragma once
/// @file
/// The host's end of processor-in-the-loop: QEMU running a -pil firmware image, a UNIX socket to it, and the
/// lockstep exchange of the PIL wire protocol over it (firmware/protocol/wire.hpp): one SENSOR frame (or RAW_SENSOR
/// frame, for an image that flies on its estimator) out, its MOTOR and TELEMETRY frames back.
///
/// Two transports carry the same bytes (PilTransport): the image's UART, QEMU's first serial port on a UNIX socket
/// QEMU connects to, as the frames travel on a vehicle; or the semihosting console, which is QEMU's stdin and
/// stdout, one end of a socket pair: a whole frame per call of the image instead of a byte per register access
/// (an exchange takes about 0.1 ms instead of 6). The decoder, the frames and what the image does with them are
/// the same; only the UART path has the image's sensor watchdog (below), since on the console the image waits
/// inside its read.
///
/// Start-up: the image sends a hello (one MOTOR and one TELEMETRY frame with sequence 0, disarmed) once its UART
/// is up; the constructor waits for it, so the first exchange is never sent to a UART that is not listening yet.
/// The hello is not counted in hostCounters(), which start afresh after it.
///
/// Every wait is bounded (poll(2) on the socket and on QEMU's stderr) and QEMU's exit is noticed at once; a
/// failure is one line, in the exception (constructor) or in error() (the exchanges). QEMU runs with
/// PR_SET_PDEATHSIG: it is killed when the thread that made the link ends, so a crashed host leaves no QEMU behind
/// (make and use the link on one long-lived thread).
///
/// The image's sensor watchdog puts the task in failsafe when no SENSOR frame arrives for 100 ms while armed:
/// a host must keep its exchanges closer than that (the answer to a watchdog is one unsolicited MOTOR and
/// TELEMETRY pair with the last sequence; waitUnsolicited() takes it, exchange() skips it as a repeat).
///
/// The exchange path allocates nothing after start-up (fixed buffers; only a failure builds its message).

#include <sys/types.h>
#include <array>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "funnelfc/protocol/wire.hpp"

namespace funnelfc::pil {

/// The bytes' way between the host and the image (see the file comment).
enum class PilTransport : std::uint8_t { Uart, Semihosting };

/// "uart" or "semihosting".
[[nodiscard]] const char* transportName(PilTransport transport);

struct PilOptions {
  std::filesystem::path image;           ///< the -pil .elf
  std::string qemu = "qemu-system-arm";  ///< found on PATH
  std::string machine = "netduinoplus2";
  PilTransport transport = PilTransport::Semihosting;
  std::filesystem::path capture_to_firmware;    ///< if set: every byte sent is also written here (raw)
  std::filesystem::path capture_from_firmware;  ///< if set: every byte received is also written here (raw)
  std::chrono::milliseconds timeout{5000};      ///< per exchange and for start-up
  /// Keep QEMU's threads (vCPU, main loop) on one CPU, the one it starts on. Every transfer passes between them;
  /// on one CPU a hand-over needs no cross-CPU wake-up, which makes an exchange faster (see RoundTripPerExchange).
  bool qemu_on_one_cpu = true;
};

/// The firmware's answer to one SENSOR frame (or an unsolicited pair: the watchdog's).
struct Answer {
  std::uint32_t sequence = 0;
  protocol::MotorFrame motor{};
  protocol::TelemetryFrame telemetry{};
};

class PilLink {
 public:
  /// Starts QEMU with the image, its transport on a socket chardev (a UNIX socket in a fresh temp dir), and
  /// connects. Throws std::runtime_error with one line (image missing or not an ARM ELF file, QEMU not found
  /// or exited — with QEMU's own stderr line —, no connection or no hello within the timeout).
  explicit PilLink(PilOptions options);
  ~PilLink();  ///< closes the socket, terminates QEMU (SIGTERM, then SIGKILL), removes the temp dir
  PilLink(const PilLink&) = delete;
  PilLink& operator=(const PilLink&) = delete;

  /// Sends one SENSOR frame with the next sequence (1, 2, ...) and waits for the MOTOR and TELEMETRY frames that
  /// answer it. False on timeout or when QEMU died (then error() says why in one line).
  bool exchange(const protocol::SensorFrame& frame, Answer& out);
  /// The same with a RAW_SENSOR frame (an image whose HELLO says it flies on its estimator); the sequence is the
  /// link's one counter whichever kind is sent.
  bool exchange(const protocol::RawSensorFrame& frame, Answer& out);
  /// Tests: raw bytes to the firmware (corrupt frames); does not advance the sequence.
  bool sendRaw(std::span<const std::uint8_t> bytes);
  /// Tests: encodes and sends a SENSOR frame with an explicit sequence, and waits for its answer like exchange().
  /// When answered, the next exchange() continues after @p sequence.
  bool exchangeWithSequence(const protocol::SensorFrame& frame, std::uint32_t sequence, Answer& out);
  bool exchangeWithSequence(const protocol::RawSensorFrame& frame, std::uint32_t sequence, Answer& out);
  /// Waits up to @p timeout for any frame from the firmware that is not an answer to a sent frame (the watchdog's):
  /// a MOTOR and a TELEMETRY frame of the same sequence.
  bool waitUnsolicited(Answer& out, std::chrono::milliseconds timeout);

  [[nodiscard]] const protocol::DecoderCounters& hostCounters() const;  ///< the host decoder's (kHostReceiver)
  /// The image's HELLO frame: the fingerprint of the configuration it flies (task::fingerprintOf) and its state
  /// source (which sensor frame it takes). A hello with an unknown state source fails the constructor.
  [[nodiscard]] const protocol::HelloFrame& hello() const { return hello_; }
  [[nodiscard]] std::uint32_t lastSequence() const;
  [[nodiscard]] const std::string& error() const;

  /// Wall time of the last successful exchange, from the first byte sent to the last byte of the answer.
  [[nodiscard]] std::chrono::nanoseconds lastRoundTrip() const { return last_round_trip_; }
  /// QEMU's process id (tests: a dead QEMU).
  [[nodiscard]] pid_t qemuPid() const { return pid_; }

 private:
  enum class Wait : std::uint8_t { Frame, Timeout, Closed };
  using TimePoint = std::chrono::steady_clock::time_point;

  void start();
  void connectUart(const std::string& qemu, TimePoint deadline);  ///< QEMU's serial port on a socket it connects to
  void connectConsole(const std::string& qemu);  ///< QEMU's stdin and stdout, where semihosting's ":tt" is
  /// Forks QEMU with @p link_args; @p console (if ≥ 0) becomes its stdin and stdout.
  void startQemu(const std::string& qemu_path, const std::vector<std::string>& link_args, int console);
  void acceptConnection(int listener, TimePoint deadline);
  [[nodiscard]] bool sendAll(std::span<const std::uint8_t> bytes, TimePoint deadline);
  /// Sends the @p n bytes encoded in tx_ (a frame of @p sequence) and waits for their answer.
  [[nodiscard]] bool exchangeEncoded(std::size_t n, std::uint32_t sequence, Answer& out);
  [[nodiscard]] Wait nextFrame(TimePoint deadline);
  [[nodiscard]] bool awaitPair(bool any_sequence, std::uint32_t sequence, TimePoint deadline, Answer& out,
                               const char* what);
  void drainQemuStderr();
  [[nodiscard]] bool qemuExited();
  [[nodiscard]] std::string qemuGoneLine();
  void fail(std::string line);
  void stop() noexcept;

  PilOptions options_;
  pid_t pid_ = -1;
  int exit_status_ = -1;          // waitpid status once QEMU has exited
  int socket_ = -1;               // the connected socket (UART or semihosting console)
  int stderr_pipe_ = -1;          // QEMU's stderr and stdout (read end)
  std::filesystem::path dir_;     // temp dir of the socket
  std::string qemu_output_;       // what QEMU printed (bounded)
  std::string startup_text_;      // what the image sent before its hello (bounded)
  bool started_ = false;          // the hello has arrived
  protocol::HelloFrame hello_{};  // the image's HELLO frame
  std::FILE* capture_to_ = nullptr;
  std::FILE* capture_from_ = nullptr;

  protocol::FrameDecoder decoder_{protocol::kHostReceiver};
  std::array<std::uint8_t, protocol::kMaxFrameBytes> tx_{};
  std::array<std::uint8_t, 4096> rx_{};
  std::size_t rx_begin_ = 0;  // rx_[rx_begin_, rx_end_): read, not yet decoded
  std::size_t rx_end_ = 0;
  std::uint32_t sequence_ = 0;
  std::size_t awaited_bytes_ = 0;  // of the pending answer, not yet received
  std::chrono::nanoseconds last_round_trip_{0};
  std::string error_;
};

}  // namespace funnelfc::pil
