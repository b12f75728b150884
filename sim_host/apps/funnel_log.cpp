// funnel-log: PX4 ULog files (a run's flight.ulg) — what is in them, one CSV per topic, and the format's rules.
//
//   funnel-log info FILE                 topics (instance, samples, rate), duration, info and parameters
//   funnel-log export FILE --out DIR     DIR/<topic>_<instance>.csv, timestamp first, unique column names
//                                        (arrays as name[i]): PlotJuggler's CSV loader reads them as they are
//   funnel-log check FILE                every rule of docs/ulog.md, one line
//
// Exit status: 0 done (check: the file keeps every rule); 2 bad input (a flag, a file that cannot be read, is
// truncated, corrupt or breaks a rule), with one line naming the byte and the rule.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <optional>
#include <set>
#include <string>

#include "cli.hpp"
#include "funnelfc/output/staged_output.hpp"
#include "funnelfc/text/printable.hpp"
#include "funnelfc/ulog/reader.hpp"

namespace {

namespace ulog = funnelfc::ulog;

constexpr int kBadInput = 2;

std::string shown(const std::string& path) { return funnelfc::text::printable(path); }

/// Seconds between the first and the last data timestamp (0 without data).
double durationS(const ulog::Log& log) {
  const auto span = log.span();
  return span ? static_cast<double>(span->second - span->first) * 1e-6 : 0.0;
}

int info(const ulog::Log& log, const std::string& file) {
  const double duration = durationS(log);
  std::printf("%s: %zu messages, %.3f s of data\n", shown(file).c_str(), log.messages, duration);
  for (const auto& [key, value] : log.info) {
    std::printf("  info %s = %s\n", key.c_str(), funnelfc::text::printable(value).c_str());
  }
  std::printf("  topics (instance, samples, rate):\n");
  for (const auto& [id, topic] : log.topics) {
    const double rate = duration > 0.0 ? static_cast<double>(topic.count) / duration : 0.0;
    std::printf("    %-34s %u %9zu %9.1f Hz\n", topic.name.c_str(), static_cast<unsigned>(topic.multi_id), topic.count,
                rate);
  }
  std::printf("  parameters (%zu):\n", log.parameters.size());
  for (const auto& [name, value] : log.parameters) {
    if (const float* f = std::get_if<float>(&value)) {
      std::printf("    %-16s %.9g\n", name.c_str(), static_cast<double>(*f));
    } else {
      std::printf("    %-16s %d\n", name.c_str(), std::get<std::int32_t>(value));
    }
  }
  return 0;
}

/// A cell: integers as such, floats with the digits that give back the same float.
void cell(std::FILE* out, const ulog::Format& format, std::size_t field, std::size_t element,
          const std::vector<std::uint8_t>& payload) {
  const double v = ulog::fieldValue(format, field, element, payload);
  switch (format.fields[field].type) {
    case ulog::Type::F32:
      std::fprintf(out, "%.9g", v);
      break;
    case ulog::Type::F64:
      std::fprintf(out, "%.17g", v);
      break;
    case ulog::Type::U64: {
      std::uint64_t u = 0;
      std::memcpy(&u, payload.data() + ulog::fieldOffset(format, field) + element * 8, sizeof(u));
      std::fprintf(out, "%llu", static_cast<unsigned long long>(u));
      break;
    }
    case ulog::Type::I64: {
      std::int64_t i = 0;
      std::memcpy(&i, payload.data() + ulog::fieldOffset(format, field) + element * 8, sizeof(i));
      std::fprintf(out, "%lld", static_cast<long long>(i));
      break;
    }
    default:
      std::fprintf(out, "%.0f", v);
  }
}

int exportCsv(const ulog::Log& log, const std::string& out_dir, bool force) {
  funnelfc::output::StagedOutput staged(out_dir, funnelfc::output::OutputKind::Folder,
                                        force ? funnelfc::output::Replace::Allow : funnelfc::output::Replace::Refuse,
                                        "--out");
  std::size_t files = 0;
  for (const auto& [id, topic] : log.topics) {
    if (topic.samples.empty()) {
      continue;
    }
    const ulog::Format& f = *topic.format;
    const std::string name = topic.name + "_" + std::to_string(topic.multi_id) + ".csv";
    std::FILE* out = std::fopen((staged.path() / name).c_str(), "w");
    if (out == nullptr) {
      throw funnelfc::output::OutputError("--out: " + name + " cannot be written");
    }
    // PX4's convention: fields named _padding* are alignment, not data (the replay records have them).
    auto padding = [&f](std::size_t i) { return f.fields[i].name.starts_with("_padding"); };
    std::set<std::string> columns;
    for (std::size_t i = 0; i < f.fields.size(); ++i) {
      if (padding(i)) {
        continue;
      }
      for (std::size_t e = 0; e < f.fields[i].count; ++e) {
        std::string column = f.fields[i].name;
        if (f.fields[i].count != 1) {
          column += "[" + std::to_string(e) + "]";
        }
        if (!columns.insert(column).second) {
          (void)std::fclose(out);
          throw ulog::FormatError("topic " + topic.name + ": column " + column + " twice");
        }
        std::fprintf(out, "%s%s", i == 0 && e == 0 ? "" : ",", column.c_str());
      }
    }
    std::fputc('\n', out);
    for (const auto& payload : topic.samples) {
      for (std::size_t i = 0; i < f.fields.size(); ++i) {
        if (padding(i)) {
          continue;
        }
        for (std::size_t e = 0; e < f.fields[i].count; ++e) {
          if (i != 0 || e != 0) {
            std::fputc(',', out);
          }
          cell(out, f, i, e, payload);
        }
      }
      std::fputc('\n', out);
    }
    if (std::fclose(out) != 0) {
      throw funnelfc::output::OutputError("--out: " + name + " could not be written completely");
    }
    ++files;
  }
  staged.commit();
  std::printf("funnel-log: wrote %zu topic files to %s\n", files, shown(out_dir).c_str());
  return 0;
}

}  // namespace

// Outside its try blocks only CLI11's setup and std::bad_alloc can throw; std::terminate's message ends those.
// NOLINTNEXTLINE(bugprone-exception-escape): see above
int main(int argc, char** argv) {
  CLI::App app{"funnel-log: PX4 ULog files (flight.ulg): info, export to CSV, check"};
  app.require_subcommand(1);
  std::string file;
  std::string out_dir;
  bool force = false;
  CLI::App* info_app = app.add_subcommand("info", "topics, rates, duration, info and parameters");
  info_app->add_option("file", file, "the ULog file")->required();
  CLI::App* export_app = app.add_subcommand("export", "one CSV per topic instance, timestamp first");
  export_app->add_option("file", file, "the ULog file")->required();
  export_app->add_option("--out", out_dir, "folder of the CSV files (written beside, renamed when complete)")
      ->required();
  export_app->add_flag("--force", force, "replace the folder --out names (kept until the new one is complete)");
  CLI::App* check_app = app.add_subcommand("check", "the format's rules (docs/ulog.md)");
  check_app->add_option("file", file, "the ULog file")->required();
  if (const std::optional<int> done = funnelfc::apps::parseCommandLine(app, argc, argv, "funnel-log")) {
    return *done;
  }
  try {
    ulog::Log log = [&] {
      try {
        return ulog::read(file);
      } catch (const ulog::FormatError& e) {
        throw ulog::FormatError(shown(file) + ": " + e.what());
      }
    }();
    if (info_app->parsed()) {
      return info(log, file);
    }
    if (export_app->parsed()) {
      return exportCsv(log, out_dir, force);
    }
    std::size_t samples = 0;
    for (const auto& [id, topic] : log.topics) {
      samples += topic.count;
    }
    std::printf("funnel-log: %s: ok (%zu messages, %zu subscriptions, %zu data messages, %zu parameters)\n",
                shown(file).c_str(), log.messages, log.topics.size(), samples, log.parameters.size());
    return 0;
  } catch (const std::exception& e) {  // FormatError, OutputError: one line
    std::cerr << "funnel-log: " << funnelfc::text::oneLine(e.what()) << '\n';
    return kBadInput;
  }
}
