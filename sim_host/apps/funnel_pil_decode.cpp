// funnel-pil-decode: decodes a recorded firmware→host PIL byte stream (MOTOR and TELEMETRY frames, possibly
// corrupt) with the protocol's FrameDecoder and writes its TELEMETRY frames as telemetry.csv, in the SITL
// runner's format, then prints one summary line with the decoder's counters.
//
// A capture holds no plant truth: the wire carries only what the firmware knows (protocol version 2 on). The
// truth columns (rho1..rho4) are written as nan, unless --truth names the run's own telemetry.csv (the host pairs
// each TELEMETRY frame with its truth of the period): then each decoded row takes the truth of the host's row with
// the same t_s, and the summary says how many rows found one.
//
// The CSV is written beside --out and renamed into place when complete; an existing --out needs --force and
// stays as it was when the decoder fails or finds nothing.
//
// Exit status: 0 at least one TELEMETRY frame was decoded (rejected frames are reported, not fatal); 1 the
// stream holds no valid TELEMETRY frame (nothing is written); 2 bad input (a flag, an unreadable or oversized
// capture, an unwritable output), with one line on stderr and no CSV.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <unordered_map>
#include <vector>

#include "cli.hpp"
#include "funnelfc/output/staged_output.hpp"
#include "funnelfc/protocol/wire.hpp"
#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/sim/recorder.hpp"
#include "funnelfc/text/printable.hpp"

namespace {

namespace protocol = funnelfc::protocol;

constexpr const char* kTool = "funnel-pil-decode";
constexpr int kDecoded = 0;
constexpr int kNoTelemetry = 1;
constexpr int kBadInput = 2;
constexpr std::size_t kReadChunkBytes = std::size_t{64} * 1024;
/// The largest capture read [bytes]: an 80 s paper run at 8 kHz is about 230 MB.
constexpr std::uintmax_t kMaxCaptureBytes = std::uintmax_t{1} << 30U;

/// What the decoder writes for the plant's truth, which no capture holds.
constexpr funnelfc::sim::PlantTruth kNoTruth = [] {
  funnelfc::sim::PlantTruth t;
  t.efficiency.fill(std::numeric_limits<float>::quiet_NaN());
  t.disturbance.fill(std::numeric_limits<float>::quiet_NaN());
  return t;
}();

/// One line `funnel-pil-decode: <flag> '<value>': <what is wrong> (<what is allowed>)` on stderr.
int refuse(const char* flag, const std::string& value, const std::string& what, const char* allowed) {
  std::cerr << kTool << ": " << flag << " '" << funnelfc::sim::printable(value) << "': " << what << " (" << allowed
            << ")\n";
  return kBadInput;
}

std::string lastError() { return std::strerror(errno); }

std::vector<std::string> cellsOf(const std::string& line) {
  std::vector<std::string> cells;
  std::size_t start = 0;
  for (std::size_t comma = line.find(','); comma != std::string::npos; comma = line.find(',', start)) {
    cells.push_back(line.substr(start, comma - start));
    start = comma + 1;
  }
  cells.push_back(line.substr(start));
  return cells;
}

/// The names of the truth's CSV columns, in the order of its fields (sim/plant_truth.hpp).
struct TruthColumns {
  std::vector<std::string>& names;
  template <class T>
  void field(const funnelfc::hal::telemetry::FieldInfo& f, const T& /*value*/) {
    if (f.on(funnelfc::hal::telemetry::kCsv)) {
      for (const std::string& n : cellsOf(f.csv)) {
        names.push_back(n);
      }
    }
  }
};

/// Fills the truth's CSV fields from the cells at @p columns (in TruthColumns order); false when a cell is not
/// a number.
struct TruthFromCells {
  const std::vector<std::string>& cells;
  const std::vector<std::size_t>& columns;
  std::size_t next = 0;
  bool ok = true;
  template <class T>
  void field(const funnelfc::hal::telemetry::FieldInfo& f, T& value) {
    if (!f.on(funnelfc::hal::telemetry::kCsv)) {
      return;
    }
    if constexpr (std::is_class_v<T>) {
      for (float& element : value) {
        ok = parse(element) && ok;
      }
    } else {
      ok = parse(value) && ok;
    }
  }
  bool parse(float& out) {
    const std::string& cell = cells[columns[next++]];
    const auto [end, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), out);
    return ec == std::errc() && end == cell.data() + cell.size();
  }
};

/// The plant's truth of each row of the host's telemetry.csv @p path, by the row's t_s cell; the reason in
/// @p why when the file cannot be read or is not a telemetry.csv of this format.
std::optional<std::unordered_map<std::string, funnelfc::sim::PlantTruth>> readTruth(const std::string& path,
                                                                                    std::string& why) {
  std::ifstream in(path);
  if (!in) {
    why = "cannot open for reading: " + lastError();
    return std::nullopt;
  }
  std::string line;
  const std::string header = funnelfc::sim::csvHeader();
  if (!std::getline(in, line) || line + "\n" != header) {
    why = "its first line is not the telemetry.csv header";
    return std::nullopt;
  }
  const std::vector<std::string> names = cellsOf(line);
  std::vector<std::string> truth_names;
  const funnelfc::sim::PlantTruth probe{};
  funnelfc::sim::visitPlantTruth(TruthColumns{truth_names}, probe);
  std::vector<std::size_t> columns;
  columns.reserve(truth_names.size());
  for (const std::string& n : truth_names) {
    columns.push_back(static_cast<std::size_t>(std::find(names.begin(), names.end(), n) - names.begin()));
  }
  const auto time_column = static_cast<std::size_t>(std::find(names.begin(), names.end(), "t_s") - names.begin());
  std::unordered_map<std::string, funnelfc::sim::PlantTruth> truth;
  for (std::size_t row = 1; std::getline(in, line); ++row) {
    const std::vector<std::string> cells = cellsOf(line);
    funnelfc::sim::PlantTruth t = kNoTruth;
    TruthFromCells fill{cells, columns};
    if (cells.size() == names.size()) {
      funnelfc::sim::visitPlantTruth(fill, t);
    }
    if (cells.size() != names.size() || !fill.ok) {
      why = "row " + std::to_string(row) + " does not hold " + std::to_string(names.size()) + " cells with numbers";
      return std::nullopt;
    }
    truth.emplace(cells[time_column], t);
  }
  return truth;
}

/// The t_s cell of a formatted row (its first).
std::string timeCell(const char* row, std::size_t size) {
  const std::string_view text(row, size);
  return std::string(text.substr(0, text.find_first_of(",\n")));
}

void printSummary(std::uint64_t rows, std::uint64_t no_step, std::uint64_t motor_frames, std::uint64_t unknown,
                  const protocol::DecoderCounters& c, const std::string& truth_path, std::uint64_t truth_rows) {
  std::printf(
      "%s: %llu telemetry rows (%llu answers without a step skipped), %llu motor frames; frames ok %u, rejected %u "
      "(crc %u, version %u, type %u, "
      "length %u, truncated %u); out of order %u (duplicate %u, reordered %u, gap %u, missing %u); bytes discarded "
      "%u\n",
      kTool, static_cast<unsigned long long>(rows), static_cast<unsigned long long>(no_step),
      static_cast<unsigned long long>(motor_frames), c.frames_ok, c.rejected(), c.crc_errors, c.version_errors,
      c.type_errors, c.length_errors, c.truncated, c.out_of_order, c.duplicates, c.reordered, c.gaps,
      c.missing_sequences, c.bytes_discarded);
  if (unknown > 0) {
    std::printf("%s: %llu frames skipped: a mode, failsafe reason or answer kind outside its enumeration\n", kTool,
                static_cast<unsigned long long>(unknown));
  }
  if (!truth_path.empty()) {
    std::printf("%s: plant truth of %llu of %llu rows from %s (the others nan)\n", kTool,
                static_cast<unsigned long long>(truth_rows), static_cast<unsigned long long>(rows),
                funnelfc::sim::printable(truth_path).c_str());
  }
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
      "summary line. The wire carries no plant truth: the truth columns (rho1..rho4) are nan, or with --truth\n"
      "taken from the row of the same t_s in the run's own telemetry.csv (written by the host).\n"
      "The CSV is written beside --out and renamed into place when complete (an existing --out needs --force).\n"
      "Exit status: 0 at least one TELEMETRY frame decoded (rejected frames are reported, not fatal);\n"
      "1 no valid TELEMETRY frame in the capture (nothing written); 2 bad input (a flag, an unreadable or\n"
      "oversized capture, an unwritable output), one line on stderr and no CSV.");
  std::string in_path;
  std::string out_path;
  app.add_option("--in", in_path, "the captured byte stream of the firmware→host direction")->required();
  app.add_option("--out", out_path, "the telemetry.csv to write")->required();
  bool force = false;
  app.add_flag("--force", force, "replace the file --out names (it is kept until the new one is complete)");
  std::string truth_path;
  app.add_option("--truth", truth_path,
                 "the run's own telemetry.csv: the plant's truth of each decoded row comes from its row of the "
                 "same t_s (without it, nan)");
  if (const std::optional<int> done = funnelfc::apps::parseCommandLine(app, argc, argv, kTool)) {
    return *done;
  }

  std::error_code ec;
  if (std::filesystem::is_directory(in_path, ec)) {
    return refuse("--in", in_path, "is a directory", "expected a capture file");
  }
  if (std::filesystem::exists(in_path, ec) && !std::filesystem::is_regular_file(in_path, ec)) {
    return refuse("--in", in_path, "is not a regular file", "expected a capture file, not a device or a pipe");
  }
  if (const std::uintmax_t size = std::filesystem::file_size(in_path, ec); !ec && size > kMaxCaptureBytes) {
    return refuse("--in", in_path, "holds " + std::to_string(size) + " bytes", "expected at most 1 GiB");
  }
  std::FILE* in = std::fopen(in_path.c_str(), "rb");
  if (in == nullptr) {
    return refuse("--in", in_path, "cannot open for reading: " + lastError(), "expected a readable capture file");
  }
  if (std::filesystem::equivalent(in_path, out_path, ec)) {
    std::fclose(in);
    return refuse("--out", out_path, "is the capture itself", "expected another file than --in");
  }
  std::optional<funnelfc::output::StagedOutput> staged;
  try {
    staged.emplace(out_path, funnelfc::output::OutputKind::File,
                   force ? funnelfc::output::Replace::Allow : funnelfc::output::Replace::Refuse, "--out");
  } catch (const funnelfc::output::OutputError& e) {
    std::fclose(in);
    std::cerr << kTool << ": " << funnelfc::text::oneLine(e.what()) << '\n';
    return kBadInput;
  }
  std::unordered_map<std::string, funnelfc::sim::PlantTruth> truth;
  if (!truth_path.empty()) {
    std::string why;
    std::optional<std::unordered_map<std::string, funnelfc::sim::PlantTruth>> read = readTruth(truth_path, why);
    if (!read) {
      std::fclose(in);
      return refuse("--truth", truth_path, why, "expected a telemetry.csv written by funnel-sim");
    }
    truth = std::move(*read);
  }
  // Written as <out>.partial (under the lock <out>.lock) and renamed at the end: a failed run leaves no CSV.
  const std::string partial = staged->path().string();
  std::FILE* out = std::fopen(partial.c_str(), "wb");
  if (out == nullptr) {
    const std::string why = lastError();
    std::fclose(in);
    return refuse("--out", out_path, "cannot create " + partial + ": " + why, "expected a writable path");
  }
  auto abandon = [&](const char* flag, const std::string& value, const std::string& what, const char* allowed) {
    std::fclose(in);
    std::fclose(out);
    return refuse(flag, value, what, allowed);  // the staged file goes with `staged`
  };

  const std::string header = funnelfc::sim::csvHeader();
  std::fwrite(header.data(), 1, header.size(), out);

  protocol::FrameDecoder decoder(protocol::kHostReceiver);
  funnelfc::sim::CsvRowFormatter formatter;
  std::array<char, funnelfc::sim::kMaxCsvRowChars> row_text{};
  std::array<std::uint8_t, kReadChunkBytes> chunk{};
  std::uint64_t rows = 0;
  std::uint64_t motor_frames = 0;
  std::uint64_t no_step = 0;     // TELEMETRY frames that answer no step
  std::uint64_t truth_rows = 0;  // rows that found their truth in --truth
  std::uint64_t unknown = 0;     // frames with a value outside its enumeration
  std::uintmax_t read_bytes = 0;
  while (true) {
    const std::size_t got = std::fread(chunk.data(), 1, chunk.size(), in);
    read_bytes += got;
    if (read_bytes > kMaxCaptureBytes) {  // a file that grows while it is read
      return abandon("--in", in_path, "holds more than 1 GiB", "expected at most 1 GiB");
    }
    std::span<const std::uint8_t> rest(chunk.data(), got);
    while (decoder.push(rest)) {
      if (const std::optional<protocol::TelemetryFrame> t = decoder.telemetryFrame()) {
        if (protocol::unknownEnumerator(*t) != nullptr) {  // the framing is sound, the meaning is not
          ++unknown;
          continue;
        }
        if (t->answer != protocol::AnswerKind::Step) {  // the boot hello, an ARM: no step, no row (as in SITL)
          ++no_step;
          continue;
        }
        funnelfc::sim::RecordRow row{protocol::toTelemetrySnapshot(*t), kNoTruth};
        std::size_t n = formatter.format(row, row_text.data(), row_text.size());
        if (!truth.empty()) {
          if (const auto found = truth.find(timeCell(row_text.data(), n)); found != truth.end()) {
            row.truth = found->second;
            n = formatter.format(row, row_text.data(), row_text.size());
            ++truth_rows;
          }
        }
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
    return refuse("--out", out_path, "write error: " + lastError(), "expected a writable path with room");
  }
  printSummary(rows, no_step, motor_frames, unknown, decoder.counters(), truth_path, truth_rows);
  if (rows == 0) {
    std::cerr << kTool << ": no valid TELEMETRY frame in " << funnelfc::output::shown(in_path) << "; "
              << funnelfc::output::shown(out_path) << " not written\n";
    return kNoTelemetry;  // a header-only CSV would replace an existing file with nothing
  }
  try {
    staged->commit();
  } catch (const funnelfc::output::OutputError& e) {
    std::cerr << kTool << ": " << funnelfc::text::oneLine(e.what()) << '\n';
    return kBadInput;
  }
  return kDecoded;
}
