#pragma once
/// @file
/// A run's flight.ulg: PX4's ULog with PX4's topics where a PX4 topic means the same thing, in PX4's frames, and
/// funnelfc's own topics for what only funnelfc has (docs/ulog.md lists every topic and field).
///
/// Frames: funnelfc's world frame is x, y horizontal and z up, its body frame x forward, y left, z up (SPEC §2),
/// read as north-west-up and forward-left-up. PX4's are north-east-down (NED) and forward-right-down (FRD):
///   position, velocity, acceleration, body rates: (x, y, z) → (x, −y, −z);
///   Euler angles (roll φ, pitch θ, yaw ψ, ZYX): → (φ, −θ, −ψ); the quaternion of FRD in NED from those.
/// funnelfc's own topics keep funnelfc's frames and names (the channels' e, δ, ξ and S as the laws see them).

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "funnelfc/hal/types.hpp"
#include "funnelfc/sim/flight_log.hpp"
#include "funnelfc/sim/plant_truth.hpp"
#include "funnelfc/task/task_config.hpp"
#include "funnelfc/ulog/ulog.hpp"

namespace funnelfc::sim {
namespace detail {
class ReplayTopics;
}

/// (x, y, z) of funnelfc's world or body frame in PX4's NED or FRD.
[[nodiscard]] std::array<float, 3> toNed(const std::array<float, 3>& v);
/// Euler angles (φ, θ, ψ) of funnelfc's frames as PX4's (φ, −θ, −ψ).
[[nodiscard]] std::array<float, 3> eulerToNed(const std::array<float, 3>& euler);
/// The quaternion (w, x, y, z) of the FRD body in NED for funnelfc's Euler angles @p euler (ZYX), w ≥ 0.
[[nodiscard]] std::array<float, 4> nedQuaternion(const std::array<float, 3>& euler);
/// Body rates (p, q, r) in funnelfc's body frame from Euler angles and their rates (ZYX).
[[nodiscard]] std::array<float, 3> bodyRates(const std::array<float, 3>& euler, const std::array<float, 3>& rates);

/// What the log's definitions hold besides the formats.
struct FlightUlogInfo {
  std::string ver_hw = "SITL";  ///< where the control task ran: "SITL", "SITL real time", "PIL <QEMU machine>"
  std::string scenario;
  std::vector<std::pair<std::string, float>> float_parameters;
  std::vector<std::pair<std::string, std::int32_t>> int_parameters;
  std::array<float, hal::kRotorCount> believed_efficiency{1.0F, 1.0F, 1.0F, 1.0F};  ///< the mixer's ρ̂
  /// The flight log's header: with it, the file also carries the replay records funnel-replay reads
  /// (flight_log.hpp); without it, none (PIL).
  std::optional<FlightLogHeader> replay;
  bool has_truth = true;  ///< the plant's truth is known (not in a replay's output): funnelfc_truth is written
};

/// The configuration's gains, rates and limits as PX4-style parameters (FFC_*, at most 16 characters).
[[nodiscard]] FlightUlogInfo flightUlogInfo(const task::TaskConfig& cfg, std::string scenario, std::string ver_hw);

/// Writes flight.ulg: start() writes the header and the definitions, write() one run row's data messages.
class FlightUlog {
 public:
  explicit FlightUlog(const std::string& path);
  ~FlightUlog();
  FlightUlog(const FlightUlog&) = delete;
  FlightUlog& operator=(const FlightUlog&) = delete;
  /// The header (timestamp @p start_us), the flag bits, every format, the info and parameter messages and the
  /// subscriptions.
  void start(const FlightUlogInfo& info, std::uint64_t start_us);
  /// The data of one control period: the PX4 topics, the channels and the replay record every period, the rest on
  /// change or at 10 Hz (status at 1 Hz). A row whose timestamp does not rise is not written at all (no topic of
  /// it); with the replay records, that makes close() fail, as the records would miss a period.
  void write(const hal::TelemetrySnapshot& s, const PlantTruth& truth);
  /// The replay records' end message, then the buffered bytes; false on an I/O error or a missed period.
  bool close();
  [[nodiscard]] const std::string& failure() const;
  [[nodiscard]] bool started() const { return started_; }
  /// Data messages the writer refused (a payload of the wrong size, a timestamp that did not rise).
  [[nodiscard]] std::uint64_t refused() const { return writer_.refused(); }

 private:
  /// msg_ids of the subscriptions.
  struct Ids {
    std::uint16_t local_position = 0;
    std::uint16_t attitude = 0;
    std::uint16_t angular_velocity = 0;
    std::uint16_t setpoint = 0;
    std::uint16_t motors = 0;
    std::uint16_t status = 0;
    std::array<std::uint16_t, hal::kChannelCount> channel{};
    std::uint16_t control = 0;
    std::uint16_t funnel_event = 0;
    std::uint16_t efficiency = 0;
    std::uint16_t loop = 0;
    std::uint16_t estimator = 0;
    std::uint16_t truth = 0;
  };
  void emit(std::uint16_t id);

  ulog::Writer writer_;
  std::unique_ptr<detail::ReplayTopics> replay_;  // with the replay records
  std::string failure_;
  bool has_truth_ = true;
  ulog::Payload payload_;
  Ids ids_{};
  bool started_ = false;
  std::array<float, hal::kRotorCount> believed_{};
  std::uint64_t last_status_us_ = 0;
  std::uint64_t last_slow_us_ = 0;
  bool any_row_ = false;
  hal::TaskMode last_mode_ = hal::TaskMode::Disarmed;
  std::array<float, hal::kRotorCount> last_true_efficiency_{};
  std::uint32_t last_fix_count_ = 0;
  std::uint64_t last_timestamp_us_ = 0;
};

}  // namespace funnelfc::sim
