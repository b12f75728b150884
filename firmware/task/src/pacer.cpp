#include "funnelfc/task/pacer.hpp"

namespace funnelfc::task {

void Pacer::start(std::uint64_t first_deadline_ns, std::uint32_t period_ns, LatePolicy policy,
                  std::uint32_t max_catch_up) {
  deadline_ns_ = first_deadline_ns;
  period_ns_ = period_ns;
  policy_ = policy;
  max_catch_up_ = max_catch_up > 0U ? max_catch_up : 1U;
  skipped_total_ = 0;
}

PacerTick Pacer::due(std::uint64_t now_ns) {
  if (now_ns < deadline_ns_) {
    return {};
  }
  // Periods whose deadline has passed, the current one included.
  const std::uint64_t passed = (now_ns - deadline_ns_) / period_ns_ + 1U;
  deadline_ns_ += passed * period_ns_;
  const std::uint64_t limit = policy_ == LatePolicy::CatchUp ? max_catch_up_ : 1U;
  const std::uint64_t run = passed < limit ? passed : limit;
  const std::uint64_t skipped = passed - run;
  skipped_total_ += skipped;
  return {static_cast<std::uint32_t>(run), static_cast<std::uint32_t>(skipped)};
}

}  // namespace funnelfc::task
