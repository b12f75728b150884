#include "funnelfc/sim/recorder.hpp"

#include <algorithm>
#include <bit>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "funnelfc/sim/scenario.hpp"

namespace funnelfc::sim {
namespace {

constexpr int kDigits = 8;  // significant digits

/// 10^k for k in [−60, 60], exact where double can hold it.
struct PowersOfTen {
  std::array<double, 121> values{};
  PowersOfTen() {
    for (int k = -60; k <= 60; ++k) {
      values[index(k)] = std::pow(10.0, k);
    }
  }
  [[nodiscard]] double operator()(int k) const { return values[index(k)]; }
  /// Slot of 10^k: k + 60, summed as int (k ≥ −60) before it becomes an index.
  [[nodiscard]] static std::size_t index(int k) {
    const int from_lowest = k + 60;
    return static_cast<std::size_t>(from_lowest);
  }
};
const PowersOfTen kPow10;

/// "00".."99", for writing two digits at a time.
struct DigitPairs {
  std::array<char, 200> chars{};
  DigitPairs() {
    for (int i = 0; i < 100; ++i) {
      chars[2 * static_cast<std::size_t>(i)] = static_cast<char>('0' + i / 10);
      chars[2 * static_cast<std::size_t>(i) + 1] = static_cast<char>('0' + i % 10);
    }
  }
  void write(char* out, std::uint32_t two_digits) const { std::memcpy(out, &chars[2 * std::size_t{two_digits}], 2); }
};
const DigitPairs kPairs;

/// "0000".."9999": eight digits in two lookups. The 40 kB table stays in the writer's cache, and it needs neither
/// four pair lookups nor their divisions by 100 (README, Benchmarks).
struct DigitQuads {
  std::array<std::uint32_t, 10000> chars{};
  DigitQuads() {
    for (std::uint32_t i = 0; i < 10000; ++i) {
      const std::array<char, 4> text{static_cast<char>('0' + i / 1000), static_cast<char>('0' + i / 100 % 10),
                                     static_cast<char>('0' + i / 10 % 10), static_cast<char>('0' + i % 10)};
      std::memcpy(&chars[i], text.data(), 4);
    }
  }
  void write(char* out, std::uint32_t four_digits) const { std::memcpy(out, &chars[four_digits], 4); }
};
const DigitQuads kQuads;

}  // namespace

char* formatFloat(char* p, float value) {
  const auto bits = std::bit_cast<std::uint32_t>(value);
  const int biased = static_cast<int>((bits >> 23U) & 0xFFU);
  if (biased == 0xFF || biased == 0) [[unlikely]] {  // nan, inf, zero, subnormals
    if (std::isnan(value)) {
      std::memcpy(p, "nan", 3);  // NOLINT(bugprone-not-null-terminated-result): a cell, not a C string
      return p + 3;
    }
    return std::to_chars(p, p + 16, value).ptr;
  }
  // Signs and exponents of telemetry change from row to row: no branch on them. Copies have fixed sizes
  // (inlined stores, no library call); what they write past the returned end is scratch.
  *p = '-';
  p += bits >> 31U;
  const double v = std::fabs(static_cast<double>(value));
  int e10 = ((biased - 127) * 1233) >> 12;  // ⌊e2·log10 2⌋: the decimal exponent or one below it
  e10 += static_cast<int>(v >= kPow10(e10 + 1));
  // NOLINTNEXTLINE(bugprone-incorrect-roundings): v ≥ 0; round half up, as the digits below expect (same text)
  auto n = static_cast<std::uint32_t>(v * kPow10(kDigits - 1 - e10) + 0.5);
  if (n >= 100'000'000U) [[unlikely]] {  // rounding carried into a ninth digit
    n = (n + 5U) / 10U;
    ++e10;
  }
  char digits[16] = {};
  kQuads.write(digits, n / 10000U);
  kQuads.write(digits + 4, n % 10000U);
  // The last significant digit, without a loop: the eight digits read as one little-endian word have their
  // trailing '0's in the top bytes; digits[0] is never '0' (n ≥ 10^7).
  std::uint64_t word = 0;
  std::memcpy(&word, digits, 8);
  const std::uint64_t nonzero = word ^ 0x3030303030303030ULL;  // a byte is zero where the digit is '0'
  const int last = (63 - std::countl_zero(nonzero)) / 8;
  if (e10 >= 0 && e10 < kDigits) {  // ddd.ddd
    const int whole = e10 + 1;
    std::memcpy(p, digits, 8);
    std::memcpy(p + whole + 1, digits + whole, 8);
    p[whole] = '.';
    return p + (last >= whole ? last + 2 : whole);
  }
  if (e10 < 0 && e10 >= -5) {  // 0.000ddd
    std::memcpy(p, "0.00000", 8);
    std::memcpy(p + 1 - e10, digits, 8);
    return p + 1 - e10 + last + 1;
  }
  p[0] = digits[0];  // d.ddde±x
  p[1] = '.';
  std::memcpy(p + 2, digits + 1, 8);
  p += last > 0 ? last + 2 : 1;
  p[0] = 'e';
  p[1] = '-';
  p += 1 + static_cast<int>(e10 < 0);
  const auto e = static_cast<std::uint32_t>(e10 < 0 ? -e10 : e10);
  if (e >= 10U) {
    kPairs.write(p, e);
    return p + 2;
  }
  *p = static_cast<char>('0' + e);
  return p + 1;
}

/// Collects a row's cells, each formatted into its own slot (formatFloat may write up to 20 bytes), then joins them:
/// the cells do not depend on one another, so their digit arithmetic overlaps instead of waiting on the previous cell's
/// length. A cell whose value has the same bits as in the previous row keeps its text: many columns (references, funnel
/// widths after they settle, efficiencies, flags) hold still for long stretches of a run.
// NOLINTNEXTLINE(cppcoreguidelines-pro-type-member-init): scratch slots, each written before it is read (primed_)
class RowWriter {
 public:
  void begin() { count_ = 0; }
  void value(float v) { value(static_cast<std::uint64_t>(std::bit_cast<std::uint32_t>(v)) | kFloatTag, v); }
  void value(std::uint64_t v) { value(v, v); }
  template <std::size_t N>
  void values(const std::array<float, N>& a) {
    for (const float v : a) {
      value(v);
    }
  }
  /// Joins the cells with ',' and ends the line; @p out holds at least kMaxCsvRowChars.
  std::size_t join(char* out) {
    char* p = out;
    for (std::size_t i = 0; i < count_; ++i) {
      std::memcpy(p, cells_[i], kCell);  // whole slot; the tail is overwritten by what follows
      p += lengths_[i];
      *p++ = ',';
    }
    if (p != out) {
      --p;  // the last ',' becomes the line end
    }
    *p++ = '\n';
    primed_ = count_;
    return static_cast<std::size_t>(p - out);
  }

 private:
  static constexpr std::size_t kCell = 24;

 public:
  static constexpr std::size_t kMaxCells = 96;

 private:
  static constexpr std::uint64_t kFloatTag = std::uint64_t{1} << 63U;  // a float's key never equals an integer's
  static_assert(kMaxCells * (kCell + 1) <= kMaxCsvRowChars);

  template <typename T>
  void value(std::uint64_t key, T v) {
    const std::size_t i = count_++;
    if (i < primed_ && keys_[i] == key) {
      return;
    }
    keys_[i] = key;
    char* cell = cells_[i];
    if constexpr (std::is_same_v<T, float>) {
      lengths_[i] = static_cast<std::uint8_t>(formatFloat(cell, v) - cell);
    } else {
      lengths_[i] = static_cast<std::uint8_t>(std::to_chars(cell, cell + kCell, v).ptr - cell);
    }
  }

  char cells_[kMaxCells][kCell];
  std::uint64_t keys_[kMaxCells];
  std::uint8_t lengths_[kMaxCells];
  std::size_t count_ = 0;
  std::size_t primed_ = 0;  // cells [0, primed_) hold the previous row's text
};

namespace {

/// The csv fields of a run row, each element one cell: floats by formatFloat, integers and enumerations as
/// decimal integers. The schema's tests fold away after inlining: the same straight-line code as a list.
struct CsvCells {
  RowWriter& w;
  template <typename T>
  void field(const hal::telemetry::FieldInfo& f, const T& value) {
    if (!f.on(hal::telemetry::kCsv)) {
      return;
    }
    if constexpr (std::is_same_v<T, float>) {
      w.value(value);
    } else if constexpr (std::is_enum_v<T> || std::is_integral_v<T>) {
      w.value(static_cast<std::uint64_t>(value));
    } else {
      w.values(value);
    }
  }
};

/// The number of cells of a run row (every csv field's elements).
struct CsvCellCount {
  std::size_t cells = 0;
  template <typename T>
  constexpr void field(const hal::telemetry::FieldInfo& f, const T& /*value*/) {
    if (f.on(hal::telemetry::kCsv)) {
      cells += hal::telemetry::kElementCount<T>;
    }
  }
};

constexpr std::size_t csvCells() {
  CsvCellCount count;
  const RecordRow row{};
  visitRunRow(count, row.snapshot, row.truth);
  return count.cells;
}

void writeRow(RowWriter& w, const RecordRow& row) {
  static_assert(csvCells() <= RowWriter::kMaxCells, "a run row has more cells than RowWriter holds");
  w.begin();
  visitRunRow(CsvCells{w}, row.snapshot, row.truth);
}

/// The header: each csv field's column names.
struct CsvColumns {
  std::string& header;
  template <typename T>
  void field(const hal::telemetry::FieldInfo& f, const T& /*value*/) {
    if (f.on(hal::telemetry::kCsv)) {
      header += header.empty() ? "" : ",";
      header += f.csv;
    }
  }
};

}  // namespace

std::string csvHeader() {
  std::string h;
  const RecordRow row{};
  visitRunRow(CsvColumns{h}, row.snapshot, row.truth);
  return h + "\n";
}

CsvRowFormatter::CsvRowFormatter() : writer_(std::make_unique<RowWriter>()) {}
CsvRowFormatter::~CsvRowFormatter() = default;

std::size_t CsvRowFormatter::format(const RecordRow& row, char* out, std::size_t capacity) {
  if (capacity < kMaxCsvRowChars) {
    return 0;
  }
  writeRow(*writer_, row);
  return writer_->join(out);
}

std::size_t formatCsvRow(const RecordRow& row, char* out, std::size_t capacity) {
  return CsvRowFormatter().format(row, out, capacity);
}

namespace {
std::filesystem::path partialOf(const std::filesystem::path& p) {
  std::filesystem::path partial = p;
  partial += ".partial";
  return partial;
}
}  // namespace

RunRecorder::RunRecorder(const std::filesystem::path& dir, bool write_csv)
    : path_(dir / "telemetry.csv"), ulog_path_(dir / "flight.ulg"), csv_buffer_(write_csv ? kCsvBufferBytes : 0) {
  static_assert(alignof(RunRecorder) == kLine);
  if (write_csv) {
    partial_ = path_;
    partial_ += ".partial";
    file_ = std::fopen(partial_.c_str(), "wb");
    if (file_ == nullptr) {
      throw std::runtime_error(partial_.string() + ": cannot open for writing");
    }
    const std::string header = csvHeader();
    std::fwrite(header.data(), 1, header.size(), file_);
  }
  writer_ = std::thread([this] { writerLoop(); });
  running_ = true;
}

RunRecorder::~RunRecorder() {
  if (running_) {
    stop_.store(true);
    writer_.join();
  }
  if (file_ != nullptr) {
    std::fclose(file_);
    std::error_code ignored;
    std::filesystem::remove(partial_, ignored);  // an unfinished recording is not presented as complete
  }
  if (ulog_) {
    ulog_.reset();
    std::error_code ignored;
    std::filesystem::remove(partialOf(ulog_path_), ignored);
  }
}

void RunRecorder::startUlog(FlightUlogInfo info) { ulog_info_ = std::move(info); }

bool RunRecorder::publish(const hal::TelemetrySnapshot& snapshot, const PlantTruth& truth) {
  const bool pushed = queue_->tryEmplace([&](RecordRow& row) {
    row.snapshot = snapshot;
    row.truth = truth;
  });
  if (!pushed) {
    ++drops_;
    return false;
  }
  return true;
}

void RunRecorder::waitForRoom() {
  // Lockstep only: the writer has its own core, so yield and go on as soon as one slot is free. A sleep would
  // idle for its whole timer slack each time the writer is a row behind.
  while (!queue_->hasRoom()) {
    std::this_thread::yield();
  }
}

void RunRecorder::writerLoop() {
  constexpr std::size_t kFlushAt = kCsvBufferBytes - kMaxCsvRowChars;
  char* const buffer = csv_buffer_.bytes();
  std::size_t used = 0;
  CsvRowFormatter csv;
  auto flush = [&] {
    if (file_ != nullptr && used > 0 && std::fwrite(buffer, 1, used, file_) != used) {
      if (!io_error_.exchange(true)) {
        csv_errno_.store(errno);
      }
    }
    used = 0;
  };
  // Each row is read where it lies in the ring (no copy out); the CSV buffer is written out after its slot is
  // free again.
  auto record = [&](const RecordRow& row) {
    if (file_ != nullptr) {
      used += csv.format(row, buffer + used, kMaxCsvRowChars);
    }
    if (ulog_info_) {
      if (!ulog_) {
        ulog_ = std::make_unique<FlightUlog>(partialOf(ulog_path_).string());
        ulog_->start(*ulog_info_, row.snapshot.timestamp_us);
      }
      ulog_->write(row.snapshot, row.truth);
    }
  };
  for (;;) {
    if (queue_->tryConsume(record)) {
      if (used >= kFlushAt) {
        flush();
      }
      rows_.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    if (stop_.load()) {
      if (queue_->size() == 0) {
        break;
      }
      continue;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  flush();
}

bool RunRecorder::close() {
  if (!running_) {
    return false;
  }
  stop_.store(true);
  writer_.join();
  running_ = false;
  bool ok = !io_error_.load();
  if (ulog_) {
    std::error_code ec;
    if (ulog_->close()) {
      std::filesystem::rename(partialOf(ulog_path_), ulog_path_, ec);
    } else {
      std::filesystem::remove(partialOf(ulog_path_), ec);
      ok = false;
    }
    ok = ok && !ec;
  }
  if (file_ != nullptr) {
    if (std::fflush(file_) != 0) {
      ok = false;
      if (csv_errno_.load() == 0) {
        csv_errno_.store(errno);
      }
    }
    std::fclose(file_);
    file_ = nullptr;
    std::error_code ec;
    if (ok) {
      std::filesystem::rename(partial_, path_, ec);
    } else {
      std::filesystem::remove(partial_, ec);
    }
    ok = ok && !ec;
  }
  return ok;
}

std::string RunRecorder::failure() const {
  if (const int err = csv_errno_.load(); err != 0) {
    return "telemetry.csv: " + std::string(std::strerror(err));
  }
  if (ulog_ && !ulog_->failure().empty()) {
    return "flight.ulg: " + ulog_->failure();
  }
  return "an I/O error";
}

}  // namespace funnelfc::sim
