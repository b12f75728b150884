#include "funnelfc/sim/campaign/campaign.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "funnelfc/sim/config_fingerprint.hpp"
#include "funnelfc/sim/config_reader.hpp"
#include "funnelfc/sim/fnv1a.hpp"

namespace funnelfc::sim::campaign {
namespace {

std::string fileBytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::uint64_t fnv1a(std::uint64_t h, const std::string& bytes) {
  for (const char c : bytes) {
    h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ULL;
  }
  return h;
}

/// A value of a choice list as a FieldValue: a number, an integer or a string.
std::optional<FieldValue> choiceValue(const toml::node& node) {
  if (const auto* f = node.as_floating_point()) {
    return FieldValue(f->get());
  }
  if (const auto* i = node.as_integer()) {
    return FieldValue(i->get());
  }
  if (const auto* s = node.as_string()) {
    return FieldValue(s->get());
  }
  return std::nullopt;
}

std::string showValue(const FieldValue& v) {
  if (const auto* s = std::get_if<std::string>(&v)) {
    return '"' + printable(*s) + '"';
  }
  std::string out;
  const std::vector<std::string> cells = formatValue(v);
  for (const std::string& c : cells) {
    out += (out.empty() ? "" : ", ") + c;
  }
  return cells.size() > 1 ? "[" + out + "]" : out;
}

const char* kindName(DispersionKind k) {
  switch (k) {
    case DispersionKind::Normal:
      return "normal";
    case DispersionKind::Choice:
      return "choice";
    case DispersionKind::Integer:
      return "integer";
    case DispersionKind::SameAs:
      return "same_as";
    case DispersionKind::RotorFaults:
      return "rotor_faults";
    case DispersionKind::Uniform:
    default:
      return "uniform";
  }
}

/// [[dispersions]] entry @p index of @p file, @p raw. "values" (choice: numbers or strings) and "count"
/// (rotor_faults: integers) are read from the table itself; TableReader checks the rest, unknown keys included.
Dispersion readDispersion(const toml::table& raw, std::size_t index, const std::string& file) {
  const std::string where = "dispersions[" + std::to_string(index) + "]";
  toml::table rest = raw;
  rest.erase("values");
  rest.erase("count");
  TableReader t(rest, where, file);
  auto failAt = [&](const std::string& key, const std::string& what) {
    throw ConfigError(file + ": field '" + where + "." + key + "': " + what);
  };
  Dispersion d;
  const std::string field = t.text("field");
  std::string why;
  std::optional<FieldPath> path = parseFieldPath(field, why);
  if (!path) {
    t.fail("field", "value \"" + printable(field) + "\" is not a field path: " + why +
                        " (expected tables by dot, arrays by [i], e.g. faults[0].efficiency[2])");
  }
  d.field = *path;
  const std::string kind = t.choice("kind", {"uniform", "normal", "choice", "integer", "same_as", "rotor_faults"});
  auto ordered = [&](const char* lo_key, const char* hi_key) {
    if (!(d.low <= d.high)) {
      t.fail(hi_key, "value " + showNumber(d.high) + " is not allowed (expected >= " + lo_key + " = " +
                         showNumber(d.low) + ")");
    }
  };
  const toml::node* values = raw.get("values");
  const toml::node* count = raw.get("count");
  if (values != nullptr && kind != "choice") {
    failAt("values", "unknown key for kind = \"" + kind + "\" (values is for kind = \"choice\")");
  }
  if (count != nullptr && kind != "rotor_faults") {
    failAt("count", "unknown key for kind = \"" + kind + "\" (count is for kind = \"rotor_faults\")");
  }
  if (kind == "uniform") {
    d.kind = DispersionKind::Uniform;
    d.low = t.number("low", kFinite);
    d.high = t.number("high", kFinite);
    ordered("low", "high");
  } else if (kind == "normal") {
    d.kind = DispersionKind::Normal;
    d.mean = t.number("mean", kFinite);
    d.sigma = t.number("sigma", kNonNegative);
    const double inf = std::numeric_limits<double>::infinity();
    d.low = t.number("low", kFinite, -inf);
    d.high = t.number("high", kFinite, inf);
    d.clipped = std::isfinite(d.low) || std::isfinite(d.high);
    ordered("low", "high");
  } else if (kind == "choice") {
    d.kind = DispersionKind::Choice;
    const toml::array* list = values != nullptr ? values->as_array() : nullptr;
    const std::string expected = "expected a non-empty array of numbers or strings";
    if (list == nullptr || list->empty()) {
      failAt("values", values == nullptr ? "missing (" + expected + ")" : "value is not allowed (" + expected + ")");
    }
    for (std::size_t i = 0; i < list->size(); ++i) {
      std::optional<FieldValue> v = choiceValue(*list->get(i));
      if (!v || (std::holds_alternative<double>(*v) && !std::isfinite(std::get<double>(*v)))) {
        failAt("values", "element " + std::to_string(i) + " is not allowed (" + expected + ", finite)");
      }
      d.values.push_back(std::move(*v));
    }
  } else if (kind == "integer") {
    d.kind = DispersionKind::Integer;
    constexpr std::int64_t kMaxExact = 9007199254740991LL;  // 2^53 − 1: exact in a double and in TOML readers
    d.low = static_cast<double>(t.integer("low", -kMaxExact, kMaxExact));
    d.high = static_cast<double>(t.integer("high", -kMaxExact, kMaxExact));
    ordered("low", "high");
  } else if (kind == "same_as") {
    d.kind = DispersionKind::SameAs;
    d.of = t.text("of");
  } else {
    d.kind = DispersionKind::RotorFaults;
    d.low = t.number("low", kClosedUnit);
    d.high = t.number("high", kClosedUnit);
    ordered("low", "high");
    const toml::array* list = count != nullptr ? count->as_array() : nullptr;
    const std::string expected = "expected a non-empty array of how many rotors fail, each an integer in [0, 4]";
    if (list == nullptr || list->empty()) {
      failAt("count", count == nullptr ? "missing (" + expected + ")" : "value is not allowed (" + expected + ")");
    }
    for (std::size_t i = 0; i < list->size(); ++i) {
      const auto* n = list->get(i)->as_integer();
      if (n == nullptr || n->get() < 0 || n->get() > 4) {
        failAt("count", "element " + std::to_string(i) + " is not allowed (" + expected + ")");
      }
      d.count.push_back(static_cast<int>(n->get()));
    }
  }
  t.finish();
  return d;
}

/// The values a dispersion can take at its edges: each is loaded through the scenario loader at load time.
std::vector<FieldValue> extremes(const Dispersion& d) {
  switch (d.kind) {
    case DispersionKind::Uniform:
      return {d.low, d.high};
    case DispersionKind::Normal: {
      // Unclipped: the mean ± 6σ stands for the tails (a draw beyond is a failed run, reported as such).
      constexpr double kTailSigmas = 6.0;
      const double lo = std::isfinite(d.low) ? d.low : d.mean - kTailSigmas * d.sigma;
      const double hi = std::isfinite(d.high) ? d.high : d.mean + kTailSigmas * d.sigma;
      return {lo, hi};
    }
    case DispersionKind::Choice:
      return d.values;
    case DispersionKind::Integer:
      return {static_cast<std::int64_t>(d.low), static_cast<std::int64_t>(d.high)};
    case DispersionKind::RotorFaults:
      return {std::vector<double>(4, d.low), std::vector<double>(4, d.high)};
    case DispersionKind::SameAs:
    default:
      return {};
  }
}

}  // namespace

std::vector<std::string> Dispersion::columns() const {
  if (kind != DispersionKind::RotorFaults) {
    return {field.text};
  }
  std::vector<std::string> out;
  for (std::size_t i = 0; i < 4; ++i) {
    out.push_back(field.text + "[" + std::to_string(i) + "]");
  }
  return out;
}

std::vector<std::string> Campaign::drawColumns() const {
  std::vector<std::string> out;
  for (const Dispersion& d : dispersions) {
    for (std::string& c : d.columns()) {
      out.push_back(std::move(c));
    }
  }
  return out;
}

std::string formatNumber(double v) {
  if (std::isnan(v)) {
    return {};
  }
  char buf[32];
  auto* const end = std::to_chars(buf, buf + sizeof buf, v).ptr;
  return std::string(buf, end);
}

std::vector<std::string> formatValue(const FieldValue& value) {
  if (const auto* d = std::get_if<double>(&value)) {
    return {formatNumber(*d)};
  }
  if (const auto* i = std::get_if<std::int64_t>(&value)) {
    return {std::to_string(*i)};
  }
  if (const auto* s = std::get_if<std::string>(&value)) {
    return {*s};
  }
  std::vector<std::string> out;
  for (const double x : std::get<std::vector<double>>(value)) {
    out.push_back(formatNumber(x));
  }
  return out;
}

namespace {

void setControllerKind(toml::table& table, const std::string& kind) {
  std::string why;
  const FieldPath path = *parseFieldPath("controller.kind", why);
  const std::string refused = setField(table, path, FieldValue(kind));
  if (!refused.empty()) {
    throw ConfigError("controller.kind: " + refused);
  }
}

/// Sets @p controller in @p table: its kind, and a variant's settings after it.
void applyController(const Campaign& c, toml::table& table, const std::string& controller) {
  const auto variant =
      std::find_if(c.variants.begin(), c.variants.end(), [&](const Variant& v) { return v.name == controller; });
  if (variant == c.variants.end()) {
    setControllerKind(table, controller);
    return;
  }
  setControllerKind(table, variant->kind);
  for (const auto& [path, value] : variant->set) {
    const std::string refused = setField(table, path, value);
    if (!refused.empty()) {
      throw ConfigError(c.file.string() + ": field 'variants." + variant->name + ".set' (" + printable(path.text) +
                        "): " + refused);
    }
  }
}

/// [variants]: each `<name> = { kind, set }`, named apart from the kinds.
std::vector<Variant> readVariants(const toml::table& root, TableReader& top) {
  std::vector<Variant> out;
  std::optional<TableReader> list = top.table("variants");
  if (!list) {
    return out;
  }
  for (const auto& [key, node] : *root.get("variants")->as_table()) {
    const std::string name(key.str());
    std::optional<TableReader> t = list->table(name);
    if (!t) {
      list->fail(name, "has the wrong type (expected a table with kind and set)");
    }
    const bool named_ok = !name.empty() && name.size() <= 64 && std::all_of(name.begin(), name.end(), [](char ch) {
      return (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '_';
    });
    if (!named_ok || std::find(kControllerKinds.begin(), kControllerKinds.end(), name) != kControllerKinds.end()) {
      list->fail(name, "is not allowed as a variant's name (expected 1 to 64 of a-z, 0-9, _, and not a kind's name)");
    }
    Variant v;
    v.name = name;
    v.kind = t->choice("kind", {kControllerKinds[0], kControllerKinds[1], kControllerKinds[2]});
    std::optional<TableReader> set = t->table("set");
    if (!set) {
      t->fail("set", "missing (expected a table of \"field.path\" = value, as in [[dispersions]] fields)");
    }
    for (const auto& [field, value] : *node.as_table()->get("set")->as_table()) {
      std::string why;
      std::optional<FieldPath> path = parseFieldPath(std::string(field.str()), why);
      if (!path) {
        set->fail(field.str(), "is not a field path (" + why + ")");
      }
      if (path->text == "controller.kind") {
        set->fail(field.str(), "is not allowed (the variant's kind is its own key, kind)");
      }
      std::optional<FieldValue> fv = choiceValue(value);
      if (const auto* b = value.as_boolean()) {
        fv = FieldValue(b->get());
      }
      if (const auto* numbers_node = value.as_array(); numbers_node != nullptr && !numbers_node->empty()) {
        std::vector<double> numbers;
        for (const toml::node& item : *numbers_node) {
          if (const std::optional<double> x = item.value<double>(); x && !item.is_boolean()) {
            numbers.push_back(*x);
          }
        }
        if (numbers.size() == numbers_node->size()) {
          fv = FieldValue(std::move(numbers));
        }
      }
      if (!fv) {
        set->fail(field.str(),
                  "has the wrong type (expected a number, an integer, a string, true/false or an array of numbers)");
      }
      v.set.emplace_back(std::move(*path), std::move(*fv));
    }
    t->finish();
    out.push_back(std::move(v));
  }
  return out;
}

void put(toml::table& table, const Dispersion& d, const FieldValue& value, const std::string& file, std::size_t index) {
  const std::string refused = setField(table, d.field, value);
  if (!refused.empty()) {
    throw ConfigError(file + ": field 'dispersions[" + std::to_string(index) + "].field': value \"" +
                      printable(d.field.text) + "\" is not allowed (" + refused + ")");
  }
}

}  // namespace

Campaign loadCampaign(const std::filesystem::path& file, std::optional<std::uint64_t> runs) {
  const std::string where = file.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    throw ConfigError(where + ": " + (std::filesystem::exists(file, ec) ? "not a regular file" : "does not exist") +
                      " (expected a campaign file, TOML)");
  }
  const toml::table root = parseTomlFile(where);
  TableReader top(root, "", where);
  Campaign c;
  c.file = file;
  std::optional<TableReader> meta = top.table("campaign");
  if (!meta) {
    top.fail("campaign", "missing (expected a [campaign] table with name, scenario, runs, seed and controllers)");
  }
  c.name = meta->text("name");
  if (c.name.empty() || c.name.size() > kMaxNameBytes) {
    meta->fail("name", "value \"" + printable(c.name) + "\" is not allowed (expected 1 to " +
                           std::to_string(kMaxNameBytes) + " bytes)");
  }
  const std::string scenario = meta->text("scenario");
  c.scenario_file = file.parent_path() / scenario;
  if (!std::filesystem::is_regular_file(c.scenario_file, ec)) {
    meta->fail("scenario", "value \"" + printable(scenario) +
                               "\" is not allowed (expected a scenario file, relative to the campaign file; " +
                               c.scenario_file.string() + " does not exist or is not a regular file)");
  }
  constexpr std::int64_t kMaxRuns = 100000000;
  c.runs = static_cast<std::uint64_t>(meta->integer("runs", 1, kMaxRuns));
  c.seed = static_cast<std::uint64_t>(meta->integer("seed", 0, 9007199254740991LL));
  c.variants = readVariants(root, top);
  std::vector<std::string_view> flyable(kControllerKinds.begin(), kControllerKinds.end());
  for (const Variant& v : c.variants) {
    flyable.emplace_back(v.name);
  }
  c.controllers = meta->choices("controllers", flyable);
  for (std::size_t i = 0; i < c.controllers.size(); ++i) {
    if (std::find(c.controllers.begin(), c.controllers.begin() + static_cast<std::ptrdiff_t>(i), c.controllers[i]) !=
        c.controllers.begin() + static_cast<std::ptrdiff_t>(i)) {
      meta->fail("controllers", "value \"" + c.controllers[i] + "\" is named twice (expected each controller once)");
    }
  }
  c.post_fault_window_s = meta->number("post_fault_window_s", kNonNegative, 5.0);
  c.lost_rms_m = meta->number("lost_rms_m", kNonNegative, 0.5);
  meta->finish();
  const std::vector<TableReader> entries = top.tables("dispersions");  // checks the type
  top.finish();
  if (runs) {
    if (*runs == 0 || *runs > static_cast<std::uint64_t>(kMaxRuns)) {
      throw ConfigError("--runs: value " + std::to_string(*runs) + " is not allowed (expected an integer in [1, " +
                        std::to_string(kMaxRuns) + "])");
    }
    c.runs = *runs;
  }
  if (!entries.empty()) {
    const toml::array& list = *root.get("dispersions")->as_array();
    for (std::size_t i = 0; i < list.size(); ++i) {
      c.dispersions.push_back(readDispersion(*list.get(i)->as_table(), i, where));
    }
  }

  // The base scenario, as the loader sees it.
  c.base = parseTomlFile(c.scenario_file.string());
  const Scenario base = loadScenario(c.base, c.scenario_file);
  c.duration_s = base.duration_s;
  c.default_controller = control::controllerKindName(base.task.controller.kind);
  for (const std::string& controller : c.controllers) {
    toml::table flown = c.base;
    applyController(c, flown, controller);
    try {
      (void)loadScenario(flown, c.scenario_file);
    } catch (const ConfigError& e) {
      throw ConfigError(where + ": field 'campaign.controllers': value \"" + controller +
                        "\" makes the base scenario invalid: " + e.what());
    }
  }

  // Each field once; same_as names another, drawn field; every path resolves in the base scenario.
  for (std::size_t i = 0; i < c.dispersions.size(); ++i) {
    Dispersion& d = c.dispersions[i];
    const std::string at = "dispersions[" + std::to_string(i) + "]";
    for (std::size_t j = 0; j < i; ++j) {
      if (c.dispersions[j].field.text == d.field.text) {
        throw ConfigError(where + ": field '" + at + ".field': value \"" + printable(d.field.text) +
                          "\" is not allowed (dispersions[" + std::to_string(j) + "] disperses it already)");
      }
    }
    if (d.kind == DispersionKind::SameAs) {
      std::string drawn;
      bool found = false;
      for (std::size_t j = 0; j < c.dispersions.size(); ++j) {
        const Dispersion& other = c.dispersions[j];
        if (other.kind == DispersionKind::SameAs) {
          continue;
        }
        drawn += (drawn.empty() ? "\"" : ", \"") + printable(other.field.text) + "\"";
        if (other.field.text == d.of) {
          d.of_index = j;
          found = true;
        }
      }
      if (!found) {
        throw ConfigError(where + ": field '" + at + ".of': value \"" + printable(d.of) +
                          "\" is not allowed (expected the field of a dispersion that is drawn: " +
                          (drawn.empty() ? std::string("there is none") : drawn) + ")");
      }
    }
    toml::table probe = c.base;
    const FieldValue sample = d.kind == DispersionKind::RotorFaults ? FieldValue(std::vector<double>(4, 1.0))
                              : d.kind == DispersionKind::SameAs    ? FieldValue(0.0)
                                                                    : extremes(d).front();
    put(probe, d, d.kind == DispersionKind::SameAs ? extremes(c.dispersions[d.of_index]).front() : sample, where, i);
  }

  // Bounds that make the scenario invalid are refused now: each drawn dispersion at each of its extremes (with the
  // fields tied to it), every other field as in the base scenario, loaded for every controller.
  for (std::size_t i = 0; i < c.dispersions.size(); ++i) {
    const Dispersion& d = c.dispersions[i];
    if (d.kind == DispersionKind::SameAs) {
      continue;
    }
    for (const FieldValue& v : extremes(d)) {
      toml::table table = c.base;
      put(table, d, v, where, i);
      for (std::size_t j = 0; j < c.dispersions.size(); ++j) {
        if (c.dispersions[j].kind == DispersionKind::SameAs && c.dispersions[j].of_index == i) {
          put(table, c.dispersions[j], v, where, j);
        }
      }
      for (const std::string& controller : c.controllers) {
        toml::table flown = table;
        applyController(c, flown, controller);
        try {
          (void)loadScenario(flown, c.scenario_file);
        } catch (const ConfigError& e) {
          throw ConfigError(where + ": field 'dispersions[" + std::to_string(i) + "]' (" + printable(d.field.text) +
                            ", " + kindName(d.kind) + "): value " + showValue(v) +
                            " makes the scenario invalid for controller " + controller + ": " + e.what());
        }
      }
    }
  }

  std::uint64_t h = fnv1a(14695981039346656037ULL, fileBytes(file));
  h = fnv1a(h, fileBytes(c.scenario_file));
  // What each controller flies on the base scenario, numbers as flown: a change to the vehicle file or to a rule
  // of the firmware's (the robust variant's constants) changes the campaign as much as an edit of this file.
  for (const std::string& controller : c.controllers) {
    toml::table flown = c.base;
    applyController(c, flown, controller);
    h = fnv1a(h, std::to_string(configFingerprint(loadScenario(flown, c.scenario_file).task)));
  }
  c.fingerprint = fnv1a(h, std::to_string(c.seed));
  return c;
}

Draw drawRun(const Campaign& c, std::uint64_t run) {
  Draw draw;
  draw.run = run;
  draw.seed = runSeed(c.seed, run);
  draw.values.resize(c.dispersions.size());
  for (std::size_t j = 0; j < c.dispersions.size(); ++j) {
    const Dispersion& d = c.dispersions[j];
    if (d.kind == DispersionKind::SameAs) {
      continue;
    }
    RandomSource rng(draw.seed, static_cast<RandomStream>(kFirstDispersionStream + j));
    auto pick = [&](std::size_t n) {
      return std::min(n - 1, static_cast<std::size_t>(rng.uniform() * static_cast<double>(n)));
    };
    switch (d.kind) {
      case DispersionKind::Uniform:
        draw.values[j] = d.low + (d.high - d.low) * rng.uniform();
        break;
      case DispersionKind::Normal:
        draw.values[j] = std::clamp(d.mean + d.sigma * rng.normal(), d.low, d.high);
        break;
      case DispersionKind::Choice:
        draw.values[j] = d.values[pick(d.values.size())];
        break;
      case DispersionKind::Integer: {
        const auto span = static_cast<std::uint64_t>(d.high - d.low) + 1U;
        const auto offset = std::min(span - 1U, static_cast<std::uint64_t>(rng.uniform() * static_cast<double>(span)));
        draw.values[j] = static_cast<std::int64_t>(d.low) + static_cast<std::int64_t>(offset);
        break;
      }
      case DispersionKind::RotorFaults: {
        // How many fail, which (a partial Fisher–Yates shuffle), then each failed rotor's efficiency: a fixed
        // count of draws (1 + 3 + 4) whatever the outcome.
        const auto failing = static_cast<std::size_t>(d.count[pick(d.count.size())]);
        std::array<std::size_t, 4> rotors = {0, 1, 2, 3};
        for (std::size_t i = 0; i < 3; ++i) {
          const std::size_t k =
              i + std::min(3 - i, static_cast<std::size_t>(rng.uniform() * static_cast<double>(4 - i)));
          std::swap(rotors[i], rotors[k]);
        }
        std::array<double, 4> level{};
        for (double& l : level) {
          l = d.low + (d.high - d.low) * rng.uniform();
        }
        std::vector<double> efficiency(4, 1.0);
        for (std::size_t i = 0; i < failing; ++i) {
          efficiency[rotors[i]] = level[i];
        }
        draw.values[j] = std::move(efficiency);
        break;
      }
      case DispersionKind::SameAs:
      default:
        break;
    }
  }
  for (std::size_t j = 0; j < c.dispersions.size(); ++j) {
    if (c.dispersions[j].kind == DispersionKind::SameAs) {
      draw.values[j] = draw.values[c.dispersions[j].of_index];
    }
  }
  return draw;
}

toml::table materialize(const Campaign& c, const Draw& draw, const std::string& controller) {
  toml::table table = c.base;
  for (std::size_t j = 0; j < c.dispersions.size(); ++j) {
    put(table, c.dispersions[j], draw.values[j], c.file.string(), j);
  }
  applyController(c, table, controller);
  return table;
}

Scenario loadMaterialized(const Campaign& c, const toml::table& table) { return loadScenario(table, c.scenario_file); }

std::string standaloneScenarioText(const Campaign& c, toml::table table) {
  if (toml::table* meta = table["scenario"].as_table()) {
    if (const auto* vehicle = meta->get_as<std::string>("vehicle")) {
      std::error_code ec;
      std::filesystem::path absolute = c.scenario_file.parent_path() / vehicle->get();
      std::filesystem::path canonical = std::filesystem::weakly_canonical(std::filesystem::absolute(absolute), ec);
      meta->insert_or_assign("vehicle", (ec ? std::filesystem::absolute(absolute) : canonical).string());
    }
  }
  std::ostringstream s;
  s << "# Materialized by funnel-campaign from " << c.file.string() << " (campaign \"" << c.name
    << "\"); the vehicle path is absolute.\n";
  s << table << '\n';
  return s.str();
}

}  // namespace funnelfc::sim::campaign
