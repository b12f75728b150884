#pragma once
/// @file
/// A campaign file (TOML): a base scenario, the runs, a master seed, the controllers to compare and the
/// dispersions of the scenario's values; each run's draws and the scenario they make (docs/campaigns.md).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "funnelfc/sim/campaign/field_path.hpp"
#include "funnelfc/sim/random.hpp"
#include "funnelfc/sim/scenario.hpp"

namespace funnelfc::sim::campaign {

/// The controller kinds a campaign may compare (the scenario key [controller] kind).
inline constexpr std::array<const char*, 3> kControllerKinds = {"ppc_nftsmc", "nftsmc", "pid_cascade"};
/// The kind a vehicle file flies when it names none.

enum class DispersionKind : std::uint8_t { Uniform, Normal, Choice, Integer, SameAs, RotorFaults };

/// One [[dispersions]] entry.
struct Dispersion {
  FieldPath field;
  DispersionKind kind = DispersionKind::Uniform;
  double low = 0.0;   ///< uniform, integer, rotor_faults (the failed rotors' efficiency), normal's clip
  double high = 0.0;  ///< the same
  double mean = 0.0;  ///< normal
  double sigma = 0.0;
  bool clipped = false;                                    ///< normal: low/high given
  std::vector<FieldValue> values;                          ///< choice
  std::string of;                                          ///< same_as: the field whose draw this one takes
  std::size_t of_index = 0;                                ///< same_as: that dispersion's index
  std::vector<int> count;                                  ///< rotor_faults: how many rotors fail, one of these
  [[nodiscard]] std::vector<std::string> columns() const;  ///< its runs.csv columns
};

/// A controller of its own name: a kind with settings put into every run's scenario after the draws
/// (`[variants.<name>]`, docs/campaigns.md), so that variants of one law fly the same draws as the kinds.
struct Variant {
  std::string name;
  std::string kind;                                   ///< one of kControllerKinds
  std::vector<std::pair<FieldPath, FieldValue>> set;  ///< in the file's order
};

/// A loaded, checked campaign.
struct Campaign {
  std::string name;
  std::filesystem::path file;           ///< the campaign file
  std::filesystem::path scenario_file;  ///< the base scenario (relative paths: to the campaign file)
  toml::table base;                     ///< the base scenario's contents
  std::uint64_t runs = 0;
  std::uint64_t seed = 0;
  std::vector<std::string> controllers;  ///< kinds and variant names, in the file's order
  std::vector<Variant> variants;         ///< the variants the file defines (each flown only if named above)
  double post_fault_window_s = 5.0;
  double lost_rms_m = 0.5;  ///< a run whose post-fault RMS is above this (or that failed safe) lost the vehicle
  std::vector<Dispersion> dispersions;
  std::string default_controller =
      control::controllerKindName(control::ControllerConfig{}.kind);  ///< the kind the base scenario flies by default
  double duration_s = 0.0;                                            ///< the base scenario's duration [s]
  std::uint64_t fingerprint = 0;  ///< FNV-1a of the campaign file's and the base scenario's bytes, and the seed

  /// The runs.csv columns of the draws, in dispersion order.
  [[nodiscard]] std::vector<std::string> drawColumns() const;
};

/// Loads @p file: every key checked, every dispersion's field resolved in the base scenario and its extreme
/// values loaded through the scenario loader for every controller; throws ConfigError with one line.
/// @p runs overrides the file's runs (--runs).
[[nodiscard]] Campaign loadCampaign(const std::filesystem::path& file,
                                    std::optional<std::uint64_t> runs = std::nullopt);

/// One run's draws: a value per dispersion (rotor_faults: four efficiencies), and the run's seed.
struct Draw {
  std::uint64_t run = 0;
  std::uint64_t seed = 0;
  std::vector<FieldValue> values;
};

/// The seed of run @p run: output number run + 1 of splitmix64 started at @p master_seed, so that a run's
/// draws depend on the master seed and its index only.
[[nodiscard]] constexpr std::uint64_t runSeed(std::uint64_t master_seed, std::uint64_t run) {
  return splitMix64Mix(master_seed + (run + 1) * kSplitMixGamma);
}

/// Run @p run's draws: dispersion j draws from its own stream (random.hpp) of the run's seed, numbered
/// kFirstDispersionStream + j, so that no dispersion's kind or bounds move another's draw.
[[nodiscard]] Draw drawRun(const Campaign& campaign, std::uint64_t run);
inline constexpr std::uint64_t kFirstDispersionStream = 64;

/// The base scenario with @p draw's values put in and @p controller's kind (and a variant's settings) set.
[[nodiscard]] toml::table materialize(const Campaign& campaign, const Draw& draw, const std::string& controller);

/// Loads a materialized scenario as if it were the base scenario file (its vehicle path relative to it).
[[nodiscard]] Scenario loadMaterialized(const Campaign& campaign, const toml::table& table);

/// @p table as a file of its own in @p folder: the vehicle path made absolute, so that `funnel-sim --scenario`
/// flies it from there.
[[nodiscard]] std::string standaloneScenarioText(const Campaign& campaign, toml::table table);

/// A drawn value as a runs.csv cell (numbers shortest round trip, rotor_faults as four cells).
[[nodiscard]] std::vector<std::string> formatValue(const FieldValue& value);

/// The shortest decimal that reads back as @p v (std::to_chars); "" for NaN, "inf"/"-inf".
[[nodiscard]] std::string formatNumber(double v);

}  // namespace funnelfc::sim::campaign
