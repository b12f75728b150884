#include "funnelfc/ulog/reader.hpp"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>

namespace funnelfc::ulog {
namespace {

[[noreturn]] void refuse(std::size_t offset, const std::string& what) {
  throw FormatError("byte " + std::to_string(offset) + ": " + what);
}

template <class T>
T load(const std::uint8_t* p) {
  T v{};
  std::memcpy(&v, p, sizeof(T));
  return v;
}

std::optional<Type> typeOf(const std::string& name) {
  static const std::map<std::string, Type> kTypes = {
      {"int8_t", Type::I8},   {"uint8_t", Type::U8},   {"int16_t", Type::I16}, {"uint16_t", Type::U16},
      {"int32_t", Type::I32}, {"uint32_t", Type::U32}, {"int64_t", Type::I64}, {"uint64_t", Type::U64},
      {"float", Type::F32},   {"double", Type::F64},   {"bool", Type::Bool},   {"char", Type::Char}};
  const auto it = kTypes.find(name);
  return it == kTypes.end() ? std::nullopt : std::optional<Type>(it->second);
}

/// "float[4]" → (F32, 4); nullopt for a type that is not basic (a nested format) or malformed.
std::optional<std::pair<Type, std::uint16_t>> parseType(const std::string& text) {
  const std::size_t open = text.find('[');
  if (open == std::string::npos) {
    const auto t = typeOf(text);
    return t ? std::optional(std::pair{*t, std::uint16_t{1}}) : std::nullopt;
  }
  if (text.back() != ']' || open + 2 > text.size() - 1) {
    return std::nullopt;
  }
  const std::string digits = text.substr(open + 1, text.size() - open - 2);
  if (digits.empty() || digits.size() > 5 || !std::all_of(digits.begin(), digits.end(), ::isdigit)) {
    return std::nullopt;
  }
  const unsigned long n = std::stoul(digits);
  const auto t = typeOf(text.substr(0, open));
  if (!t || n == 0 || n > 65535) {
    return std::nullopt;
  }
  return std::pair{*t, static_cast<std::uint16_t>(n)};
}

Format parseFormat(const std::string& text, std::size_t offset) {
  const std::size_t colon = text.find(':');
  if (colon == std::string::npos || colon == 0) {
    refuse(offset, "format \"" + text.substr(0, 40) + "\" has no name (expected \"name:type field;...\")");
  }
  Format f;
  f.name = text.substr(0, colon);
  std::size_t pos = colon + 1;
  while (pos < text.size()) {
    const std::size_t end = text.find(';', pos);
    if (end == std::string::npos) {
      refuse(offset, "format " + f.name + ": field \"" + text.substr(pos) + "\" does not end with ';'");
    }
    const std::string item = text.substr(pos, end - pos);
    const std::size_t space = item.find(' ');
    if (space == std::string::npos || space == 0 || space + 1 >= item.size()) {
      refuse(offset, "format " + f.name + ": field \"" + item + "\" is not \"type name\"");
    }
    const auto type = parseType(item.substr(0, space));
    if (!type) {
      refuse(offset, "format " + f.name + ": field \"" + item +
                         "\" is not of a basic type (nested types are not "
                         "allowed)");
    }
    f.fields.push_back(Field{type->first, item.substr(space + 1), type->second});
    pos = end + 1;
  }
  if (f.fields.empty() || f.fields[0].type != Type::U64 || f.fields[0].count != 1 || f.fields[0].name != "timestamp") {
    refuse(offset, "format " + f.name + ": the first field is not \"uint64_t timestamp\"");
  }
  return f;
}

/// An info or parameter message: "type name" key and its value bytes.
std::pair<std::string, std::string> keyOf(const std::uint8_t* body, std::size_t size, std::size_t offset) {
  if (size < 1 || body[0] == 0 || 1U + body[0] > size) {
    refuse(offset, "key length " + std::to_string(size < 1 ? 0 : body[0]) + " does not fit the message");
  }
  const std::string key(reinterpret_cast<const char*>(body + 1), body[0]);
  const std::size_t space = key.find(' ');
  if (space == std::string::npos) {
    refuse(offset, "key \"" + key + "\" is not \"type name\"");
  }
  return {key.substr(0, space), key.substr(space + 1)};
}

}  // namespace

std::optional<std::pair<std::uint64_t, std::uint64_t>> Log::span() const {
  std::optional<std::pair<std::uint64_t, std::uint64_t>> s;
  for (const auto& [id, topic] : topics) {
    for (const auto& payload : topic.samples) {
      const auto t = load<std::uint64_t>(payload.data());
      s = s ? std::pair{std::min(s->first, t), std::max(s->second, t)} : std::pair{t, t};
    }
  }
  return s;
}

Log parse(std::span<const std::uint8_t> bytes, const KeepTopic& keep) {
  Log log;
  if (bytes.size() < kHeaderBytes) {
    refuse(bytes.size(), "truncated: " + std::to_string(bytes.size()) + " bytes, less than the 16-byte header");
  }
  if (!std::equal(kMagic.begin(), kMagic.end(), bytes.begin())) {
    refuse(0, "not a ULog file (the magic is not \"ULog\" 01 12 35)");
  }
  if (bytes[7] != kVersion) {
    refuse(7, "version " + std::to_string(bytes[7]) + " (expected 1)");
  }
  log.start_us = load<std::uint64_t>(bytes.data() + 8);
  std::size_t pos = kHeaderBytes;
  std::map<std::uint16_t, std::uint64_t> last_timestamp;
  std::map<std::uint16_t, bool> kept;
  bool data_seen = false;
  while (pos < bytes.size()) {
    if (pos + 3 > bytes.size()) {
      refuse(pos, "truncated: a message header needs 3 bytes, " + std::to_string(bytes.size() - pos) + " left");
    }
    const auto size = load<std::uint16_t>(bytes.data() + pos);
    const std::uint8_t type = bytes[pos + 2];
    const std::size_t body_at = pos + 3;
    if (body_at + size > bytes.size()) {
      refuse(pos, "truncated: a message of " + std::to_string(size) + " bytes, " +
                      std::to_string(bytes.size() - body_at) + " left");
    }
    const std::uint8_t* body = bytes.data() + body_at;
    if (log.messages == 0 && type != kFlagBitsMsg) {
      refuse(pos, "the first message is not the flag bits ('B')");
    }
    switch (type) {
      case kFlagBitsMsg: {
        if (log.messages != 0) {
          refuse(pos, "a second flag-bits message");
        }
        if (size != kFlagBitsBytes) {
          refuse(pos, "the flag-bits message has " + std::to_string(size) + " bytes (expected 40)");
        }
        if (std::any_of(body + 8, body + 16, [](std::uint8_t b) { return b != 0; })) {
          refuse(pos + 3 + 8, "incompatible flags set (this reader knows none)");
        }
        break;
      }
      case kFormatMsg: {
        if (data_seen) {
          refuse(pos, "a format after data");
        }
        Format f = parseFormat(std::string(reinterpret_cast<const char*>(body), size), pos);
        if (log.formats.contains(f.name)) {
          refuse(pos, "format " + f.name + " is defined twice");
        }
        log.formats.emplace(f.name, std::move(f));
        break;
      }
      case kInfoMsg: {
        const auto [kind, name] = keyOf(body, size, pos);
        const std::size_t value_at = 1U + body[0];
        if (kind.rfind("char[", 0) == 0) {
          log.info[name] = std::string(reinterpret_cast<const char*>(body + value_at), size - value_at);
        } else {
          log.info[name] = "(" + kind + ")";
        }
        break;
      }
      case kParameterMsg: {
        const auto [kind, name] = keyOf(body, size, pos);
        const std::size_t value_at = 1U + body[0];
        if (size - value_at != 4 || (kind != "float" && kind != "int32_t")) {
          refuse(pos, "parameter " + name + " of type " + kind + " with " + std::to_string(size - value_at) +
                          " value bytes (expected float or int32_t, 4 bytes)");
        }
        if (kind == "float") {
          log.parameters[name] = load<float>(body + value_at);
        } else {
          log.parameters[name] = load<std::int32_t>(body + value_at);
        }
        break;
      }
      case kSubscriptionMsg: {
        if (size < 4) {
          refuse(pos, "a subscription of " + std::to_string(size) + " bytes");
        }
        Topic t;
        t.multi_id = body[0];
        const auto msg_id = load<std::uint16_t>(body + 1);
        t.name = std::string(reinterpret_cast<const char*>(body + 3), size - 3U);
        const auto f = log.formats.find(t.name);
        if (f == log.formats.end()) {
          refuse(pos, "subscription " + std::to_string(msg_id) + " to " + t.name + ", which has no format");
        }
        if (log.topics.contains(msg_id)) {
          refuse(pos, "msg_id " + std::to_string(msg_id) + " subscribed twice");
        }
        t.format = &f->second;
        kept[msg_id] = !keep || keep(t.name);
        log.topics.emplace(msg_id, std::move(t));
        break;
      }
      case kDataMsg: {
        data_seen = true;
        if (size < 2) {
          refuse(pos, "a data message of " + std::to_string(size) + " bytes");
        }
        const auto msg_id = load<std::uint16_t>(body);
        const auto it = log.topics.find(msg_id);
        if (it == log.topics.end()) {
          refuse(pos, "data of msg_id " + std::to_string(msg_id) + ", which is not subscribed");
        }
        const std::size_t payload = size - 2U;
        if (payload != it->second.format->size()) {
          refuse(pos, it->second.name + " data of " + std::to_string(payload) + " bytes (its format has " +
                          std::to_string(it->second.format->size()) + ")");
        }
        const auto ts = load<std::uint64_t>(body + 2);
        const auto last = last_timestamp.find(msg_id);
        if (last != last_timestamp.end() && ts <= last->second) {
          refuse(pos, it->second.name + " timestamp " + std::to_string(ts) + " does not rise (after " +
                          std::to_string(last->second) + ")");
        }
        last_timestamp[msg_id] = ts;
        ++it->second.count;
        if (kept[msg_id]) {
          it->second.samples.emplace_back(body + 2, body + size);
          it->second.offsets.push_back(pos);
        }
        break;
      }
      case kLoggingMsg:
        if (size < 9) {
          refuse(pos, "a logged string of " + std::to_string(size) + " bytes");
        }
        ++log.logged_strings;
        break;
      case 'M':  // multi info, default parameters, sync, dropout: valid, not used here
      case 'Q':
      case 'S':
      case 'O':
      case 'R':  // remove subscription
        break;
      default:
        refuse(pos, "unknown message type " + std::to_string(type));
    }
    ++log.messages;
    pos = body_at + size;
  }
  if (log.messages == 0) {
    refuse(pos, "no flag-bits message (the file ends after the header)");
  }
  for (const char* key : {"sys_name", "ver_sw", "ver_hw"}) {
    if (!log.info.contains(key)) {
      refuse(pos, std::string("no info message ") + key);
    }
  }
  if (log.topics.empty()) {
    refuse(pos, "no subscription");
  }
  return log;
}

Log read(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw FormatError("cannot be read");
  }
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parse(bytes);
}

std::size_t fieldOffset(const Format& format, std::size_t field) {
  std::size_t offset = 0;
  for (std::size_t i = 0; i < field; ++i) {
    offset += sizeOf(format.fields[i].type) * format.fields[i].count;
  }
  return offset;
}

double fieldValue(const Format& format, std::size_t field, std::size_t element,
                  const std::vector<std::uint8_t>& payload) {
  const Field& f = format.fields[field];
  const std::uint8_t* p = payload.data() + fieldOffset(format, field) + element * sizeOf(f.type);
  switch (f.type) {
    case Type::I8:
      return load<std::int8_t>(p);
    case Type::U8:
    case Type::Bool:
    case Type::Char:
      return load<std::uint8_t>(p);
    case Type::I16:
      return load<std::int16_t>(p);
    case Type::U16:
      return load<std::uint16_t>(p);
    case Type::I32:
      return load<std::int32_t>(p);
    case Type::U32:
      return load<std::uint32_t>(p);
    case Type::I64:
      return static_cast<double>(load<std::int64_t>(p));
    case Type::U64:
      return static_cast<double>(load<std::uint64_t>(p));
    case Type::F32:
      return load<float>(p);
    case Type::F64:
      return load<double>(p);
  }
  return 0.0;
}

}  // namespace funnelfc::ulog
