#include "funnelfc/sim/flight_log_writer.hpp"

#include <cerrno>
#include <cstdio>
#include <system_error>

#include "flight_log_codec.hpp"
#include "funnelfc/sim/fnv1a.hpp"

namespace funnelfc::sim {
namespace {

using namespace detail;  // the codec shared with the format, and the records' hash

constexpr std::size_t kWriteBufferBytes = std::size_t{64} * 1024;

/// Little-endian encoder into a fixed-size record: the per-step path, with no size checks or growth per field.
class RecordEncoder {
 public:
  explicit RecordEncoder(std::uint8_t* out) : p_(out) {}
  void u32(std::uint32_t v) { uint(v, 4); }

 private:
  void uint(std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) {
      *p_++ = static_cast<std::uint8_t>(v >> (8 * i));
    }
  }
  std::uint8_t* p_;
};

}  // namespace

FlightLogWriter::~FlightLogWriter() { abandon(); }

void FlightLogWriter::abandon() {
  if (file_ != nullptr) {
    (void)flush();  // what was appended stays readable for a post-mortem; the missing trailer marks it incomplete
    std::fclose(file_);
    file_ = nullptr;
  }
}

bool FlightLogWriter::open(const std::filesystem::path& path, const FlightLogHeader& header) {
  if (file_ != nullptr || header.scenario.size() > kMaxTextBytes || header.switching.size() > kMaxTextBytes) {
    return false;
  }
  path_ = path;
  partial_ = path;
  partial_ += ".partial";
  std::error_code ignored;
  std::filesystem::remove(path_, ignored);  // an earlier run's log must not pass for this one's
  file_ = std::fopen(partial_.c_str(), "wb");
  if (file_ == nullptr) {
    errno_ = errno;
    return false;
  }
  // Touched once here, so that the pages are in place before the first record (not faulted in one by one as
  // the run appends).
  buffer_.assign(kWriteBufferBytes + kRecordBytes, 0);
  buffer_.clear();
  count_ = 0;
  hash_ = kFnvOffset;
  records_crc_state_ = kCrcInit;
  failed_ = false;
  const std::vector<std::uint8_t> head = encodeHeader(header);
  header_crc_ = crc32(std::span(head).first(head.size() - 4));  // the header ends with this CRC
  return put(head.data(), head.size());
}

bool FlightLogWriter::append(const FlightLogRecord& record) { return append(snapshotFromRecord(record)); }

bool FlightLogWriter::append(const hal::TelemetrySnapshot& snapshot) {
  if (file_ == nullptr || failed_) {
    return false;
  }
  // Encoded in place at the end of the buffer: no allocation per step (the buffer's capacity covers a record
  // more than the flush threshold).
  const std::size_t at = buffer_.size();
  buffer_.resize(at + kRecordBytes);
  std::uint8_t* bytes = buffer_.data() + at;
  encodePayload(snapshot, bytes);
  const std::uint32_t crc = crcUpdate(kCrcInit, bytes, kRecordPayloadBytes) ^ kCrcInit;
  hash_ = fnvUpdate(hash_, bytes, kRecordPayloadBytes);
  RecordEncoder(bytes + kRecordPayloadBytes).u32(crc);
  records_crc_state_ = crcUpdate(records_crc_state_, bytes + kRecordPayloadBytes, 4);
  ++count_;
  return buffer_.size() < kWriteBufferBytes || flush();
}

bool FlightLogWriter::put(const std::uint8_t* bytes, std::size_t size) {
  buffer_.insert(buffer_.end(), bytes, bytes + size);
  return buffer_.size() < kWriteBufferBytes || flush();
}

bool FlightLogWriter::flush() {
  if (!buffer_.empty() && !failed_) {
    failed_ = std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size();
    if (failed_ && errno_ == 0) {
      errno_ = errno;
    }
  }
  buffer_.clear();
  return !failed_;
}

bool FlightLogWriter::close() {
  if (file_ == nullptr) {
    return false;
  }
  const std::vector<std::uint8_t> trailer = encodeTrailer(count_, header_crc_, records_crc_state_ ^ kCrcInit);
  bool ok = !failed_ && put(trailer.data(), trailer.size()) && flush();
  ok = std::fflush(file_) == 0 && ok;
  ok = std::fclose(file_) == 0 && ok;
  file_ = nullptr;
  if (!ok) {
    errno_ = errno_ != 0 ? errno_ : errno;
    return false;
  }
  std::error_code ec;
  std::filesystem::rename(partial_, path_, ec);
  return !ec;
}

}  // namespace funnelfc::sim
