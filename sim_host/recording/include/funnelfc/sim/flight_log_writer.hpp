#pragma once
/// @file
/// The streaming writer of a flight log (format in flight_log.hpp): the run recorder appends a record per
/// control period on its writer thread.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "funnelfc/hal/types.hpp"
#include "funnelfc/sim/flight_log.hpp"

namespace funnelfc::sim {

/// Writes a log. Buffered; open(), append() and close() are called from one thread at a time, in order.
///
/// The file is written as `<path>.partial` and renamed to @p path by close(), after the trailer: a run that
/// stops early leaves no file under the final name. open() removes an existing file at @p path, so an
/// earlier run's log cannot pass for this one's.
class FlightLogWriter {
 public:
  FlightLogWriter() = default;
  ~FlightLogWriter();  ///< abandons an open log: the .partial file stays, without trailer
  FlightLogWriter(const FlightLogWriter&) = delete;
  FlightLogWriter& operator=(const FlightLogWriter&) = delete;

  /// Starts a log; false when a log is already open, a text field is longer than kMaxTextBytes, or the file
  /// cannot be created.
  [[nodiscard]] bool open(const std::filesystem::path& path, const FlightLogHeader& header);
  /// Adds one period; false when no log is open or on an I/O error (sticky until the next open()).
  bool append(const hal::TelemetrySnapshot& snapshot);
  bool append(const FlightLogRecord& record);
  /// Writes the trailer, flushes, closes and renames; false on an I/O error or when no log is open.
  bool close();

  [[nodiscard]] bool isOpen() const { return file_ != nullptr; }
  /// The errno of the first failed open or write (0: none).
  [[nodiscard]] int errorNumber() const { return errno_; }
  [[nodiscard]] std::uint64_t records() const { return count_; }
  /// hashRecords() of what was appended so far.
  [[nodiscard]] std::uint64_t recordsHash() const { return hash_; }

 private:
  bool put(const std::uint8_t* bytes, std::size_t size);
  bool flush();
  void abandon();

  std::FILE* file_ = nullptr;
  std::filesystem::path path_;
  std::filesystem::path partial_;
  std::vector<std::uint8_t> buffer_;
  std::uint64_t count_ = 0;
  std::uint64_t hash_ = 0;
  std::uint32_t header_crc_ = 0;
  std::uint32_t records_crc_state_ = 0;
  bool failed_ = false;
  int errno_ = 0;
};

}  // namespace funnelfc::sim
