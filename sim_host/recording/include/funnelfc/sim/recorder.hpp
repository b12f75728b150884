#pragma once
/// @file
/// Host telemetry sink that records every snapshot to telemetry.csv on its own thread.

#include <array>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "funnelfc/hal/host/resident.hpp"
#include "funnelfc/hal/host/spsc_queue.hpp"
#include "funnelfc/hal/types.hpp"
#include "funnelfc/sim/flight_ulog.hpp"
#include "funnelfc/sim/plant_truth.hpp"

namespace funnelfc::sim {

/// One run row: the task's snapshot and the plant's truth of the same period. Its CSV columns are the fields
/// that the schemas mark csv, in visitRunRow() order (hal/telemetry_schema.hpp, sim/plant_truth.hpp).
struct RecordRow {
  hal::TelemetrySnapshot snapshot;
  PlantTruth truth{};
};

/// The CSV header, one name per column, in row order, from the schemas' column names.
[[nodiscard]] std::string csvHeader();
/// Writes @p value with 8 significant digits and no trailing zeros, fixed for 1e-5 ≤ |v| < 1e8 (0.00125, 1400)
/// and scientific otherwise (1.25e-7); 0, nan, inf, -inf as such. Returns the end; @p out must have 24 bytes
/// of room, which may be scribbled past the end. The relative rounding error is at most 5e-8, float's own precision; an
/// exact round trip of every float would need 9 digits, so bit-exact comparisons use the binary snapshots, not the CSV
/// text.
char* formatFloat(char* out, float value);
inline constexpr std::size_t kMaxCsvRowChars = 2560;

class RowWriter;

/// Formats rows of one CSV stream. It keeps the previous row's cells and formats again only the values whose
/// bits changed, so a stream costs less than its rows formatted one by one; the text is the same.
class CsvRowFormatter {
 public:
  CsvRowFormatter();
  ~CsvRowFormatter();
  CsvRowFormatter(const CsvRowFormatter&) = delete;
  CsvRowFormatter& operator=(const CsvRowFormatter&) = delete;
  /// Formats @p row as one CSV line (with '\n') into @p out; returns the characters written, 0 when
  /// @p capacity is below kMaxCsvRowChars.
  std::size_t format(const RecordRow& row, char* out, std::size_t capacity);

 private:
  std::unique_ptr<RowWriter> writer_;
};

/// Formats @p row alone as one CSV line (with '\n') into @p out; returns the characters written.
std::size_t formatCsvRow(const RecordRow& row, char* out, std::size_t capacity);

/// Telemetry sink of a run folder: publish() never blocks; a writer thread drains the queue into telemetry.csv
/// (optional) and flight.ulg (PX4's ULog for the field's tools, with the records funnel-replay reads;
/// flight_ulog.hpp). Each file is written as `<name>.partial` and renamed by close().
class RunRecorder {
 public:
  /// 2048 rows (about 0.8 MB): 2 s at 1 kHz, 0.25 s at 8 kHz of writer stall before a row is dropped, and small
  /// enough to stay in cache between the task and the writer.
  static constexpr std::size_t kQueueCapacity = 2048;

  /// Records into @p dir; throws std::runtime_error with one line when a file cannot be created.
  RunRecorder(const std::filesystem::path& dir, bool write_csv);
  ~RunRecorder();
  RunRecorder(const RunRecorder&) = delete;
  RunRecorder& operator=(const RunRecorder&) = delete;

  /// flight.ulg's definitions (with FlightUlogInfo::replay, the replay records too); call once after arming,
  /// before the first publish() (without it, no flight.ulg).
  void startUlog(FlightUlogInfo info);

  /// Enqueues one run row: the task's @p snapshot and the plant's @p truth of that period; false (and counted)
  /// when the queue is full.
  bool publish(const hal::TelemetrySnapshot& snapshot, const PlantTruth& truth);
  /// Lockstep runs: waits until the queue has room, so that no row is dropped. Never called by the task.
  void waitForRoom();
  /// Drains the queue, closes the file and gives it its final name; false on an I/O error.
  bool close();
  /// Why close() failed: the file and the system's reason (e.g. "telemetry.csv: No space left on device").
  [[nodiscard]] std::string failure() const;
  [[nodiscard]] std::uint64_t drops() const { return drops_; }
  [[nodiscard]] std::uint64_t rows() const { return rows_.load(); }

 private:
  void writerLoop();

  static constexpr std::size_t kCsvBufferBytes = std::size_t{1} << 20;  // CSV text between two writes
  /// What one thread writes while the other runs sits on lines of its own: a line that both write moves
  /// between the cores on every row and slows the control loop itself.
  static constexpr std::size_t kLine = 128;  // two lines: the adjacent-line prefetcher pairs them

  // Set up before the writer starts, then read only.
  std::filesystem::path path_;
  std::filesystem::path partial_;
  std::FILE* file_ = nullptr;  // telemetry.csv.partial, or null without CSV
  std::filesystem::path ulog_path_;
  // Set before the first push: the release/acquire of the queue orders it.
  std::optional<FlightUlogInfo> ulog_info_;
  bool running_ = false;
  // The ring and the CSV buffer are resident from the start (hal/host/resident.hpp): neither thread takes a
  // page fault on them during the run.
  hal::host::Resident<hal::host::SpscQueue<RecordRow, kQueueCapacity>> queue_;
  hal::host::ResidentRegion csv_buffer_;
  std::thread writer_;

  // The task's thread.
  alignas(kLine) std::uint64_t drops_ = 0;

  // The writer thread. flight.ulg is opened there, on its first row, so that its buffer comes from that thread's
  // heap, away from the task's data.
  alignas(kLine) std::unique_ptr<FlightUlog> ulog_;
  std::atomic<bool> io_error_{false};
  std::atomic<int> csv_errno_{0};  ///< the first failed CSV write's errno
  std::atomic<std::uint64_t> rows_{0};

  // Written once, at the end.
  alignas(kLine) std::atomic<bool> stop_{false};
};

}  // namespace funnelfc::sim
