#pragma once
// One progress line on the terminal for the tools' long work (funnel-sim, funnel-replay, funnel-campaign): done,
// rate and time left, redrawn in place at most four times a second. Silent when standard error is not a terminal
// (logs, pipes, CI) or when the tool was given --quiet; clear() removes the line before the tool prints its result.

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

namespace funnelfc::apps {

/// "42 s", "3 min 5 s", "1 h 2 min".
inline std::string shortDuration(double seconds) {
  const long long s = std::llround(seconds);
  if (s < 60) {
    return std::to_string(s) + " s";
  }
  if (s < 3600) {
    return std::to_string(s / 60) + " min " + std::to_string(s % 60) + " s";
  }
  return std::to_string(s / 3600) + " h " + std::to_string((s % 3600) / 60) + " min";
}

/// The text of one progress line: "  12.3 / 80.0 s (15 %), 410 s/s, about 5 s left" (@p unit after the
/// counts, @p rate_unit after the rate).
inline std::string progressText(double done, double total, double elapsed_s, const char* unit, const char* rate_unit) {
  char head[160];
  const double pct = total > 0.0 ? 100.0 * done / total : 100.0;
  std::snprintf(head, sizeof head, "  %.6g / %.6g %s (%.0f %%)", done, total, unit, pct);
  std::string line = head;
  if (elapsed_s > 0.0 && done > 0.0) {
    const double rate = done / elapsed_s;
    char tail[96];
    std::snprintf(tail, sizeof tail, ", %.4g %s", rate, rate_unit);
    line += tail;
    if (done < total) {
      line += ", about " + shortDuration((total - done) / rate) + " left";
    }
  }
  return line;
}

class ProgressLine {
 public:
  using Clock = std::chrono::steady_clock;
  /// Shown only when @p wanted (not --quiet) and standard error is a terminal.
  ProgressLine(bool wanted, const char* unit, const char* rate_unit)
      : shown_(wanted && isatty(STDERR_FILENO) != 0), unit_(unit), rate_unit_(rate_unit), start_(Clock::now()) {}
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;
  ~ProgressLine() { clear(); }

  [[nodiscard]] bool shown() const { return shown_; }

  /// @p done of @p total; redraws when a quarter second has passed since the last drawing (and at the end).
  void update(double done, double total) {
    if (!shown_) {
      return;
    }
    const Clock::time_point now = Clock::now();
    if (now < next_ && done < total) {
      return;
    }
    next_ = now + std::chrono::milliseconds(250);
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const std::string text = progressText(done, total, elapsed, unit_, rate_unit_);
    std::fprintf(stderr, "\r%-78s", text.c_str());
    std::fflush(stderr);
    drawn_ = true;
  }
  /// Removes the line (the tool's next output starts at the line's beginning).
  void clear() {
    if (drawn_) {
      std::fprintf(stderr, "\r%78s\r", "");
      std::fflush(stderr);
      drawn_ = false;
    }
  }

 private:
  bool shown_;
  const char* unit_;
  const char* rate_unit_;
  Clock::time_point start_;
  Clock::time_point next_{};
  bool drawn_ = false;
};

}  // namespace funnelfc::apps
