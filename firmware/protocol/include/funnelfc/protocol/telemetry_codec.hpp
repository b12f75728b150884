#pragma once
/// @file
/// The telemetry fields one output carries (hal/telemetry_schema.hpp: kWire for the PIL TELEMETRY frame, kLog
/// for the flight log's records) as little-endian bytes, in schema order. Firmware code: constexpr, no heap.
///
/// Layout rule: each field's elements follow one another; a field whose elements are 4 bytes or wider starts on a
/// multiple of 4 from the start of the block, the bytes skipped are zero (padding). Floats are their IEEE-754 bit
/// patterns (NaN payloads and −0 survive), enumerations their underlying integer. Nothing is copied as raw struct
/// bytes.

#include <bit>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "funnelfc/hal/telemetry_schema.hpp"
#include "funnelfc/hal/types.hpp"

namespace funnelfc::protocol {
namespace codec {

template <class T>
using Element = hal::telemetry::StoredType<typename hal::telemetry::FieldShape<std::remove_const_t<T>>::Element>;

/// Where a field whose elements are @p element_bytes wide starts, the block being at @p at.
constexpr std::size_t fieldStart(std::size_t at, std::size_t element_bytes) {
  return element_bytes >= 4 ? (at + 3U) & ~std::size_t{3} : at;
}

template <class T>
constexpr auto stored(const T& value) {
  if constexpr (std::is_same_v<T, float>) {
    return std::bit_cast<std::uint32_t>(value);
  } else if constexpr (std::is_enum_v<T>) {
    return static_cast<std::underlying_type_t<T>>(value);
  } else {
    return value;
  }
}

/// Counts the bytes of the block of @p Carrier.
template <std::uint8_t Carrier>
struct Counter {
  std::size_t at = 0;
  template <class T>
  constexpr void field(const hal::telemetry::FieldInfo& f, const T& /*value*/) {
    if (f.on(Carrier)) {
      at = fieldStart(at, sizeof(Element<T>)) + sizeof(Element<T>) * hal::telemetry::kElementCount<T>;
    }
  }
};

template <std::uint8_t Carrier>
struct Writer {
  std::uint8_t* out = nullptr;
  std::size_t at = 0;

  template <class T>
  constexpr void field(const hal::telemetry::FieldInfo& f, const T& value) {
    if (!f.on(Carrier)) {
      return;
    }
    for (const std::size_t start = fieldStart(at, sizeof(Element<T>)); at < start; ++at) {
      out[at] = 0;
    }
    if constexpr (std::is_class_v<T>) {
      for (const auto& element : value) {
        put(stored(element));
      }
    } else {
      put(stored(value));
    }
  }

  template <class U>
  constexpr void put(U value) {
    for (std::size_t i = 0; i < sizeof(U); ++i) {
      out[at++] = static_cast<std::uint8_t>(value >> (8U * i));
    }
  }
};

template <std::uint8_t Carrier>
struct Reader {
  const std::uint8_t* in = nullptr;
  std::size_t at = 0;
  std::uint32_t padding = 0;  ///< the padding bytes read, or-ed: 0 when they were zero

  template <class T>
  constexpr void field(const hal::telemetry::FieldInfo& f, T& value) {
    if (!f.on(Carrier)) {
      return;
    }
    for (const std::size_t start = fieldStart(at, sizeof(Element<T>)); at < start; ++at) {
      padding |= in[at];
    }
    if constexpr (std::is_class_v<T>) {
      for (auto& element : value) {
        element = take<std::remove_reference_t<decltype(element)>>();
      }
    } else {
      value = take<T>();
    }
  }

  template <class T>
  constexpr T take() {
    using U = decltype(stored(T{}));
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < sizeof(U); ++i) {
      v |= static_cast<std::uint64_t>(in[at++]) << (8U * i);
    }
    if constexpr (std::is_same_v<T, float>) {
      return std::bit_cast<float>(static_cast<std::uint32_t>(v));
    } else {
      return static_cast<T>(v);
    }
  }
};

/// Copies the fields of @p Carrier (visitTelemetryPair: to, from).
template <std::uint8_t Carrier>
struct Copier {
  template <class T>
  constexpr void field(const hal::telemetry::FieldInfo& f, T& to, const T& from) {
    if (f.on(Carrier)) {
      to = from;
    }
  }
};

}  // namespace codec

/// Bytes of the block of @p Carrier.
template <std::uint8_t Carrier>
consteval std::size_t telemetryBytes() {
  codec::Counter<Carrier> counter;
  const hal::TelemetrySnapshot snapshot{};
  hal::telemetry::visitTelemetry(counter, snapshot);
  return counter.at;
}

/// Writes the fields of @p Carrier of @p s at @p out (telemetryBytes<Carrier>() bytes); returns the bytes written.
template <std::uint8_t Carrier>
// NOLINTNEXTLINE(readability-non-const-parameter): written through the Writer it is handed to
constexpr std::size_t writeTelemetry(const hal::TelemetrySnapshot& s, std::uint8_t* out) {
  codec::Writer<Carrier> w{out};
  hal::telemetry::visitTelemetry(w, s);
  return w.at;
}

/// What readTelemetry() found besides the fields.
struct ReadResult {
  std::size_t bytes = 0;     ///< telemetryBytes<Carrier>()
  bool padding_zero = true;  ///< every padding byte was zero
};

/// Reads the fields of @p Carrier from @p in into @p s; the fields the block does not carry are left as they are.
template <std::uint8_t Carrier>
constexpr ReadResult readTelemetry(const std::uint8_t* in, hal::TelemetrySnapshot& s) {
  codec::Reader<Carrier> r{in};
  hal::telemetry::visitTelemetry(r, s);
  return {r.at, r.padding == 0};
}

/// The fields of @p s that @p Carrier carries; every other field (and LoopStats beyond the schema) is zero.
template <std::uint8_t Carrier>
constexpr hal::TelemetrySnapshot carriedFields(const hal::TelemetrySnapshot& s) {
  hal::TelemetrySnapshot out{};
  codec::Copier<Carrier> copier;
  hal::telemetry::visitTelemetryPair(copier, out, s);
  return out;
}

}  // namespace funnelfc::protocol
