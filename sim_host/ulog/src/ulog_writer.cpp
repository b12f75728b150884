#include <cerrno>
#include <cstring>
#include <limits>
#include <type_traits>

#include "funnelfc/ulog/ulog.hpp"

namespace funnelfc::ulog {
namespace {

constexpr std::size_t kFlushBytes = std::size_t{1} << 16;
constexpr std::size_t kMaxMessageBytes = std::numeric_limits<std::uint16_t>::max();
constexpr std::size_t kBufferBytes = kFlushBytes + 3 + kMaxMessageBytes;

template <class T>
requires std::is_arithmetic_v<T>
void append(std::vector<std::uint8_t>& out, T value) {
  const auto* p = reinterpret_cast<const std::uint8_t*>(&value);
  out.insert(out.end(), p, p + sizeof(T));
}

void appendText(std::vector<std::uint8_t>& out, std::string_view text) {
  out.insert(out.end(), text.begin(), text.end());
}

}  // namespace

std::size_t sizeOf(Type t) {
  switch (t) {
    case Type::I8:
    case Type::U8:
    case Type::Bool:
    case Type::Char:
      return 1;
    case Type::I16:
    case Type::U16:
      return 2;
    case Type::I32:
    case Type::U32:
    case Type::F32:
      return 4;
    case Type::I64:
    case Type::U64:
    case Type::F64:
      return 8;
  }
  return 0;
}

const char* typeName(Type t) {
  switch (t) {
    case Type::I8:
      return "int8_t";
    case Type::U8:
      return "uint8_t";
    case Type::I16:
      return "int16_t";
    case Type::U16:
      return "uint16_t";
    case Type::I32:
      return "int32_t";
    case Type::U32:
      return "uint32_t";
    case Type::I64:
      return "int64_t";
    case Type::U64:
      return "uint64_t";
    case Type::F32:
      return "float";
    case Type::F64:
      return "double";
    case Type::Bool:
      return "bool";
    case Type::Char:
      return "char";
  }
  return "?";
}

std::size_t Format::size() const {
  std::size_t n = 0;
  for (const Field& f : fields) {
    n += sizeOf(f.type) * f.count;
  }
  return n;
}

std::string Format::text() const {
  std::string t = name + ":";
  for (const Field& f : fields) {
    t += typeName(f.type);
    if (f.count != 1) {
      t += "[" + std::to_string(f.count) + "]";
    }
    t += " " + f.name + ";";
  }
  return t;
}

Writer::Writer(const std::string& path)
    : file_(std::fopen(path.c_str(), "wb")), buffer_(std::make_unique_for_overwrite<std::uint8_t[]>(kBufferBytes)) {
  if (file_ == nullptr) {
    error_ = path + ": " + std::strerror(errno);
  }
}

Writer::Writer() : in_memory_(true), buffer_(std::make_unique_for_overwrite<std::uint8_t[]>(kBufferBytes)) {}

Writer::~Writer() {
  if (file_ != nullptr) {
    (void)std::fclose(file_);
  }
}

void Writer::begin(std::uint64_t timestamp_us) {
  std::memcpy(buffer_.get() + used_, kMagic.data(), kMagic.size());
  buffer_[used_ + kMagic.size()] = kVersion;
  std::memcpy(buffer_.get() + used_ + kMagic.size() + 1, &timestamp_us, sizeof(timestamp_us));
  used_ += kHeaderBytes;
  const std::array<std::uint8_t, kFlagBitsBytes> flags{};  // no compat or incompat flag, nothing appended
  message(kFlagBitsMsg, flags);
}

std::size_t Writer::format(const Format& f) {
  const std::string text = f.text();
  message(kFormatMsg, {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()});
  formats_.push_back(f);
  return formats_.size() - 1;
}

void Writer::keyValue(std::uint8_t type, const std::string& key, std::span<const std::uint8_t> value) {
  std::vector<std::uint8_t> body;
  body.push_back(static_cast<std::uint8_t>(key.size()));
  appendText(body, key);
  body.insert(body.end(), value.begin(), value.end());
  message(type, body);
}

void Writer::info(std::string_view key, std::string_view value) {
  keyValue(kInfoMsg, "char[" + std::to_string(value.size()) + "] " + std::string(key),
           {reinterpret_cast<const std::uint8_t*>(value.data()), value.size()});
}

void Writer::parameter(std::string_view name, float value) {
  std::array<std::uint8_t, sizeof(float)> bytes{};
  std::memcpy(bytes.data(), &value, sizeof(value));
  keyValue(kParameterMsg, "float " + std::string(name), bytes);
}

void Writer::parameter(std::string_view name, std::int32_t value) {
  std::array<std::uint8_t, sizeof(std::int32_t)> bytes{};
  std::memcpy(bytes.data(), &value, sizeof(value));
  keyValue(kParameterMsg, "int32_t " + std::string(name), bytes);
}

std::uint16_t Writer::subscribe(std::size_t format_index, std::uint8_t multi_id) {
  const auto msg_id = static_cast<std::uint16_t>(subscriptions_.size());
  std::vector<std::uint8_t> body;
  body.push_back(multi_id);
  append(body, msg_id);
  appendText(body, formats_.at(format_index).name);
  message(kSubscriptionMsg, body);
  subscriptions_.push_back(Subscription{formats_.at(format_index).size()});
  return msg_id;
}

bool Writer::data(std::uint16_t msg_id, std::span<const std::uint8_t> payload) {
  if (msg_id >= subscriptions_.size()) {
    ++refused_;
    return false;
  }
  Subscription& s = subscriptions_[msg_id];
  std::uint64_t timestamp = 0;
  if (payload.size() != s.size || payload.size() < sizeof(timestamp)) {
    ++refused_;
    return false;
  }
  std::memcpy(&timestamp, payload.data(), sizeof(timestamp));
  if (s.any && timestamp <= s.last_timestamp) {
    ++refused_;  // ULog's readers expect each subscription's timestamps to rise
    return false;
  }
  s.any = true;
  s.last_timestamp = timestamp;
  // The hot path: one header and one copy into the buffer, which has room for a whole message past kFlushBytes.
  const auto size = static_cast<std::uint16_t>(payload.size() + sizeof(msg_id));
  std::uint8_t* out = buffer_.get() + used_;
  std::memcpy(out, &size, sizeof(size));
  out[2] = kDataMsg;
  std::memcpy(out + 3, &msg_id, sizeof(msg_id));
  std::memcpy(out + 5, payload.data(), payload.size());
  used_ += 3U + size;
  if (used_ >= kFlushBytes) {
    flush();
  }
  return true;
}

void Writer::log(char level, std::uint64_t timestamp_us, std::string_view text) {
  std::vector<std::uint8_t> body;
  body.push_back(static_cast<std::uint8_t>(level));
  append(body, timestamp_us);
  appendText(body, text.substr(0, kMaxMessageBytes - body.size()));
  message(kLoggingMsg, body);
}

void Writer::message(std::uint8_t type, std::span<const std::uint8_t> body) {
  if (body.size() > kMaxMessageBytes) {
    error_ = error_.empty() ? "a ULog message of " + std::to_string(body.size()) + " bytes (at most 65535)" : error_;
    return;
  }
  const auto size = static_cast<std::uint16_t>(body.size());
  std::uint8_t* out = buffer_.get() + used_;
  std::memcpy(out, &size, sizeof(size));
  out[2] = type;
  if (!body.empty()) {
    std::memcpy(out + 3, body.data(), body.size());
  }
  used_ += 3U + body.size();
  if (used_ >= kFlushBytes) {
    flush();
  }
}

void Writer::flush() {
  if (in_memory_ && error_.empty()) {
    memory_.insert(memory_.end(), buffer_.get(), buffer_.get() + used_);
  }
  if (file_ != nullptr && error_.empty() && used_ > 0 && std::fwrite(buffer_.get(), 1, used_, file_) != used_) {
    error_ = std::strerror(errno);
  }
  used_ = 0;
}

bool Writer::close() {
  flush();
  if (file_ != nullptr) {
    if (std::fclose(file_) != 0 && error_.empty()) {
      error_ = std::strerror(errno);
    }
    file_ = nullptr;
  }
  return error_.empty();
}

}  // namespace funnelfc::ulog
