#include "funnelfc/sim/recorder.hpp"

#include <charconv>
#include <chrono>
#include <stdexcept>
#include <vector>

#include "funnelfc/sim/scenario.hpp"

namespace funnelfc::sim {
namespace {

class RowWriter {
 public:
  RowWriter(char* out, std::size_t capacity) : p_(out), end_(out + capacity) {}
  void value(float v) {
    p_ = std::to_chars(p_, end_, v).ptr;
    *p_++ = ',';
  }
  void value(std::uint64_t v) {
    p_ = std::to_chars(p_, end_, v).ptr;
    *p_++ = ',';
  }
  template <std::size_t N>
  void values(const std::array<float, N>& a) {
    for (const float v : a) {
      value(v);
    }
  }
  char* end() {
    p_[-1] = '\n';  // the last separator becomes the line end
    return p_;
  }

 private:
  char* p_;
  char* end_;
};

}  // namespace

std::string csvHeader() {
  std::string h = "t_s,mode,x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad,x_ref,y_ref,z_ref,roll_ref,pitch_ref,yaw_ref";
  for (const char* prefix : {"e_", "delta_", "xi_", "s_"}) {
    for (const char* ch : kChannelNames) {
      h += std::string(",") + prefix + ch;
    }
  }
  h += ",u1x,u1y,u1z,thrust_n,torque_roll_nm,torque_pitch_nm,torque_yaw_nm";
  h += ",omega1,omega2,omega3,omega4,motor1,motor2,motor3,motor4,rho1,rho2,rho3,rho4";
  h += ",funnel_events,funnel_event,saturated\n";
  return h;
}

std::size_t formatCsvRow(const RecordRow& row, char* out, std::size_t capacity) {
  const hal::TelemetrySnapshot& s = row.snapshot;
  RowWriter w(out, capacity);
  w.value(s.time_s);
  w.value(static_cast<std::uint64_t>(s.mode));
  w.values(s.position_m);
  w.values(s.attitude_rad);
  w.values(s.reference);
  w.values(s.error);
  w.values(s.delta);
  w.values(s.xi);
  w.values(s.surface);
  w.values(s.accel_cmd_m_s2);
  w.value(s.thrust_n);
  w.values(s.torque_nm);
  w.values(s.motors.rotor_speed_rad_s);
  w.values(s.motors.normalized);
  w.values(row.efficiency);
  w.value(static_cast<std::uint64_t>(s.funnel_events));
  w.value(static_cast<std::uint64_t>(s.funnel_event_mask));
  w.value(static_cast<std::uint64_t>(s.saturated));
  return static_cast<std::size_t>(w.end() - out);
}

CsvRecorder::CsvRecorder(std::filesystem::path path) : path_(std::move(path)) {
  partial_ = path_;
  partial_ += ".partial";
  file_ = std::fopen(partial_.c_str(), "wb");
  if (file_ == nullptr) {
    throw std::runtime_error(partial_.string() + ": cannot open for writing");
  }
  const std::string header = csvHeader();
  std::fwrite(header.data(), 1, header.size(), file_);
  writer_ = std::thread([this] { writerLoop(); });
}

CsvRecorder::~CsvRecorder() {
  if (file_ != nullptr) {
    stop_.store(true);
    writer_.join();
    std::fclose(file_);
    std::error_code ignored;
    std::filesystem::remove(partial_, ignored);  // an unfinished recording is not presented as complete
  }
}

bool CsvRecorder::publish(const hal::TelemetrySnapshot& snapshot) {
  if (!queue_.tryPush(RecordRow{snapshot, efficiency_})) {
    ++drops_;
    return false;
  }
  return true;
}

void CsvRecorder::waitForRoom() const {
  while (queue_.size() >= kQueueCapacity) {
    std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
}

void CsvRecorder::writerLoop() {
  constexpr std::size_t kFlushAt = 1U << 20;
  std::vector<char> buffer(kFlushAt + kMaxCsvRowChars);
  std::size_t used = 0;
  RecordRow row{};
  auto flush = [&] {
    if (used > 0 && std::fwrite(buffer.data(), 1, used, file_) != used) {
      io_error_.store(true);
    }
    used = 0;
  };
  for (;;) {
    if (queue_.tryPop(row)) {
      used += formatCsvRow(row, buffer.data() + used, kMaxCsvRowChars);
      rows_.fetch_add(1, std::memory_order_relaxed);
      if (used >= kFlushAt) {
        flush();
      }
      continue;
    }
    if (stop_.load()) {
      if (queue_.size() == 0) {
        break;
      }
      continue;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  flush();
}

bool CsvRecorder::close() {
  if (file_ == nullptr) {
    return false;
  }
  stop_.store(true);
  writer_.join();
  const bool ok = std::fflush(file_) == 0 && !io_error_.load();
  std::fclose(file_);
  file_ = nullptr;
  std::error_code ec;
  if (ok) {
    std::filesystem::rename(partial_, path_, ec);
  }
  return ok && !ec;
}

}  // namespace funnelfc::sim
