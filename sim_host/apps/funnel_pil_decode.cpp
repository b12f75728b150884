// funnel-pil-decode: decodes a recorded firmware→host PIL byte stream (MOTOR and TELEMETRY frames, possibly
// corrupt) with the protocol's FrameDecoder and writes its TELEMETRY frames as telemetry.csv, in the SITL
// runner's format, then prints one summary line with the decoder's counters.
//
// Exit status: 0 at least one TELEMETRY frame was decoded (rejected frames are reported, not fatal); 1 the
// stream holds no valid TELEMETRY frame (the CSV is written with its header only); 2 bad input (a flag, an
// unreadable capture, an unwritable output), with one line on stderr and no CSV.

#include <CLI/CLI.hpp>
#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <optional>
#include <span>
#include <string>
#include <system_error>

#include "cli.hpp"
#include "funnelfc/protocol/wire.hpp"
#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/sim/recorder.hpp"

namespace {

namespace protocol = funnelfc::protocol;

constexpr const char* kTool = "funnel-pil-decode";
constexpr int kDecoded = 0;
constexpr int kNoTelemetry = 1;
constexpr int kBadInput = 2;
constexpr std::size_t kReadChunkBytes = std::size_t{64} * 1024;

/// One line `funnel-pil-decode: <flag> '<value>': <what is wrong> (<what is allowed>)` on stderr.
int refuse(const char* flag, const std::string& value, const std::string& what, const char* allowed) {
  std::cerr << kTool << ": " << flag << " '" << funnelfc::sim::printable(value) << "': " << what << " (" << allowed
            << ")\n";
  return kBadInput;
}

std::string lastError() { return std::strerror(errno); }

void printSummary(std::uint64_t rows, std::uint64_t no_step, std::uint64_t motor_frames,
                  const protocol::DecoderCounters& c) {
  std::printf(
      "%s: %llu telemetry rows (%llu answers without a step skipped), %llu motor frames; frames ok %u, rejected %u (crc %u, version %u, type %u, "
      "length %u, truncated %u); out of order %u (duplicate %u, reordered %u, gap %u, missing %u); bytes discarded "
      "%u\n",
      kTool, static_cast<unsigned long long>(rows), static_cast<unsigned long long>(no_step),
      static_cast<unsigned long long>(motor_frames), c.frames_ok,
      c.rejected(), c.crc_errors, c.version_errors, c.type_errors, c.length_errors, c.truncated, c.out_of_order,
      c.duplicates, c.reordered, c.gaps, c.missing_sequences, c.bytes_discarded);
}

}  // namespace

// Outside its try blocks only CLI11's setup and std::bad_alloc can throw; std::terminate's message ends those.
// NOLINTNEXTLINE(bugprone-exception-escape): see above
int main(int argc, char** argv) {
  CLI::App app{
      "funnel-pil-decode: decodes a firmware→host PIL UART capture (MOTOR and TELEMETRY frames) into telemetry.csv"};
  app.footer(
      "Every TELEMETRY frame that answers a step (not the boot hello, not an ARM) becomes one row of the SITL\n"
      "runner's telemetry.csv format; corrupt, truncated and out-of-place bytes are skipped and counted in the\n"
      "summary line.\n"
      "Exit status: 0 at least one TELEMETRY frame decoded (rejected frames are reported, not fatal);\n"
      "1 no valid TELEMETRY frame in the capture (the CSV holds its header only); 2 bad input (a flag, an\n"
      "unreadable capture, an unwritable output), one line on stderr and no CSV.");
  std::string in_path;
  std::string out_path;
  app.add_option("--in", in_path, "the captured byte stream of the firmware→host direction")->required();
  app.add_option("--out", out_path, "the telemetry.csv to write")->required();
  if (const std::optional<int> done = funnelfc::apps::parseCommandLine(app, argc, argv, kTool)) {
    return *done;
  }

  std::error_code ec;
  if (std::filesystem::is_directory(in_path, ec)) {
    return refuse("--in", in_path, "is a directory", "expected a capture file");
  }
  std::FILE* in = std::fopen(in_path.c_str(), "rb");
  if (in == nullptr) {
    return refuse("--in", in_path, "cannot open for reading: " + lastError(), "expected a readable capture file");
  }
  if (std::filesystem::equivalent(in_path, out_path, ec)) {
    std::fclose(in);
    return refuse("--out", out_path, "is the capture itself", "expected another file than --in");
  }
  if (std::filesystem::is_directory(out_path, ec)) {
    std::fclose(in);
    return refuse("--out", out_path, "is a directory", "expected a file path");
  }
  // Written as <out>.partial and renamed at the end, like the runner's files: a failed run leaves no CSV.
  const std::string partial = out_path + ".partial";
  std::FILE* out = std::fopen(partial.c_str(), "wb");
  if (out == nullptr) {
    const std::string why = lastError();
    std::fclose(in);
    return refuse("--out", out_path, "cannot create " + partial + ": " + why, "expected a writable path");
  }
  auto abandon = [&](const char* flag, const std::string& value, const std::string& what, const char* allowed) {
    std::fclose(in);
    std::fclose(out);
    std::filesystem::remove(partial, ec);
    return refuse(flag, value, what, allowed);
  };

  const std::string header = funnelfc::sim::csvHeader();
  std::fwrite(header.data(), 1, header.size(), out);

  protocol::FrameDecoder decoder(protocol::kHostReceiver);
  funnelfc::sim::CsvRowFormatter formatter;
  std::array<char, funnelfc::sim::kMaxCsvRowChars> row_text{};
  std::array<std::uint8_t, kReadChunkBytes> chunk{};
  std::uint64_t rows = 0;
  std::uint64_t motor_frames = 0;
  std::uint64_t no_step = 0;  // TELEMETRY frames that answer no step
  while (true) {
    const std::size_t got = std::fread(chunk.data(), 1, chunk.size(), in);
    std::span<const std::uint8_t> rest(chunk.data(), got);
    while (decoder.push(rest)) {
      if (const std::optional<protocol::TelemetryFrame> t = decoder.telemetryFrame()) {
        if (t->answer != protocol::AnswerKind::Step) {  // the boot hello, an ARM: no step, no row (as in SITL)
          ++no_step;
          continue;
        }
        const funnelfc::sim::RecordRow row{protocol::toTelemetrySnapshot(*t), t->efficiency};
        const std::size_t n = formatter.format(row, row_text.data(), row_text.size());
        std::fwrite(row_text.data(), 1, n, out);
        ++rows;
      } else if (decoder.motorFrame()) {
        ++motor_frames;
      }
    }
    if (got < chunk.size()) {
      break;
    }
  }
  if (std::ferror(in) != 0) {
    return abandon("--in", in_path, "read error: " + lastError(), "expected a readable capture file");
  }
  decoder.flush();
  std::fclose(in);
  const bool written = std::ferror(out) == 0;
  if (std::fclose(out) != 0 || !written) {
    std::filesystem::remove(partial, ec);
    return refuse("--out", out_path, "write error: " + lastError(), "expected a writable path with room");
  }
  std::filesystem::rename(partial, out_path, ec);
  if (ec) {
    const std::string why = ec.message();
    std::filesystem::remove(partial, ec);
    return refuse("--out", out_path, "cannot rename " + partial + ": " + why, "expected a writable path");
  }
  printSummary(rows, no_step, motor_frames, decoder.counters());
  return rows > 0 ? kDecoded : kNoTelemetry;
}
