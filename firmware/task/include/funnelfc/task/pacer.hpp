#pragma once
/// @file
/// Fixed-rate pacing with an explicit late-tick policy.

#include <cstdint>

namespace funnelfc::task {

/// What to do with periods whose deadline passed while the loop was late.
enum class LatePolicy : std::uint8_t {
  Skip,     ///< run one step now and drop the missed ones (counted); the default
  CatchUp,  ///< run the missed steps back to back, at most max_catch_up, drop the rest (counted)
};

/// How many steps to run after a wake-up.
struct PacerTick {
  std::uint32_t run = 0;      ///< steps to run now
  std::uint32_t skipped = 0;  ///< periods dropped
};

/// Deadlines at start + k·period. The caller sleeps until deadline(), then asks due() what to run.
class Pacer {
 public:
  /// @param max_catch_up ≥ 1 steps run back to back under CatchUp.
  void start(std::uint64_t first_deadline_ns, std::uint32_t period_ns, LatePolicy policy,
             std::uint32_t max_catch_up = 4);

  /// The next deadline [ns].
  [[nodiscard]] std::uint64_t deadline() const { return deadline_ns_; }

  /// Woken at @p now_ns: the steps to run and the periods dropped; advances the deadline past @p now_ns.
  /// Before the deadline (an early wake-up) nothing is due.
  PacerTick due(std::uint64_t now_ns);

  [[nodiscard]] std::uint64_t skippedTotal() const { return skipped_total_; }
  [[nodiscard]] LatePolicy policy() const { return policy_; }

 private:
  std::uint64_t deadline_ns_ = 0;
  std::uint32_t period_ns_ = 1'000'000;
  LatePolicy policy_ = LatePolicy::Skip;
  std::uint32_t max_catch_up_ = 4;
  std::uint64_t skipped_total_ = 0;
};

}  // namespace funnelfc::task
