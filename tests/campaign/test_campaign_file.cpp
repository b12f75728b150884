// The campaign file, its dispersions' field paths, the draws of a run and the scenario they make.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>
#include <variant>

#include "campaign_files.hpp"
#include "funnelfc/control/robust_variant.hpp"
#include "funnelfc/sim/campaign/campaign.hpp"
#include "funnelfc/sim/campaign/field_path.hpp"
#include "funnelfc/sim/config_reader.hpp"

namespace funnelfc::test {
namespace {

using sim::campaign::Campaign;
using sim::campaign::drawRun;
using sim::campaign::FieldPath;
using sim::campaign::FieldValue;
using sim::campaign::loadCampaign;
using sim::campaign::parseFieldPath;
using sim::campaign::setField;
using ::testing::HasSubstr;

FieldPath path(const std::string& text) {
  std::string why;
  std::optional<FieldPath> p = parseFieldPath(text, why);
  EXPECT_TRUE(p.has_value()) << why;
  return p.value_or(FieldPath{});
}

class CampaignFile : public ::testing::Test {
 protected:
  Campaign load(const std::string& text, std::optional<std::uint64_t> runs = std::nullopt) {
    writeText(dir / "c.toml", text);
    return loadCampaign(dir / "c.toml", runs);
  }
  /// The one line loadCampaign() refuses @p text with.
  std::string refusal(const std::string& text) {
    try {
      (void)load(text);
    } catch (const sim::ConfigError& e) {
      return e.what();
    }
    ADD_FAILURE() << "accepted: " << text;
    return {};
  }
  TempDir dir;
};

TEST(CampaignFieldPath, ParsesTablesByDotAndArraysByIndex) {
  const FieldPath p = path("faults[0].efficiency[2]");
  ASSERT_EQ(p.steps.size(), 2U);
  EXPECT_EQ(p.steps[0].key, "faults");
  EXPECT_EQ(p.steps[0].indices, std::vector<std::size_t>{0});
  EXPECT_EQ(p.steps[1].key, "efficiency");
  EXPECT_EQ(p.steps[1].indices, std::vector<std::size_t>{2});
}

TEST(CampaignFieldPath, RefusesMalformedPaths) {
  for (const char* bad : {"", "a..b", "a[", "a[x]", "a[1", ".a", "a.", "a b", "a[-1]"}) {
    std::string why;
    EXPECT_FALSE(parseFieldPath(bad, why).has_value()) << bad;
    EXPECT_FALSE(why.empty()) << bad;
  }
}

TEST(CampaignFieldPath, SetsExistingValuesAndCreatesMissingTables) {
  toml::table t = toml::parse("[[faults]]\ntime_s = 40.0\nefficiency = [1.0, 1.0, 1.0, 1.0]\n");
  EXPECT_EQ(setField(t, path("faults[0].efficiency[2]"), FieldValue(0.5)), "");
  EXPECT_EQ(setField(t, path("plant.mass_factor"), FieldValue(1.05)), "");
  EXPECT_EQ(setField(t, path("sensors.seed"), FieldValue(std::int64_t{9})), "");
  EXPECT_DOUBLE_EQ(t["faults"][0]["efficiency"][2].value_or(0.0), 0.5);
  EXPECT_DOUBLE_EQ(t["plant"]["mass_factor"].value_or(0.0), 1.05);
  EXPECT_EQ(t["sensors"]["seed"].value_or(std::int64_t{0}), 9);
}

TEST(CampaignFieldPath, RefusesAnIndexPastTheEndAPathThroughAValueAndAMissingArrayOfTables) {
  toml::table t = toml::parse("[initial]\nposition_m = [0.0, 0.0, 0.0]\n[[faults]]\ntime_s = 40.0\n");
  EXPECT_THAT(setField(t, path("faults[1].time_s"), FieldValue(1.0)), HasSubstr("past the end of 'faults'"));
  EXPECT_THAT(setField(t, path("initial.position_m[3]"), FieldValue(1.0)), HasSubstr("past the end"));
  EXPECT_THAT(setField(t, path("initial.position_m[0].x"), FieldValue(1.0)), HasSubstr("not a table"));
  EXPECT_THAT(setField(t, path("disturbances[0].scale"), FieldValue(1.0)), HasSubstr("does not exist"));
  EXPECT_THAT(setField(t, path("initial"), FieldValue(1.0)), HasSubstr("is a table"));
  EXPECT_THAT(setField(t, path("initial.position_m"), FieldValue(1.0)), HasSubstr("is an array"));
}

TEST_F(CampaignFile, LoadsTheDefaultCampaign) {
  const std::filesystem::path file = kSourceDir / "sim_host/campaigns/paper_faults.toml";
  const Campaign c = loadCampaign(file);
  EXPECT_EQ(c.name, "paper_faults");
  EXPECT_EQ(c.runs, 1000U);
  EXPECT_EQ(c.controllers.size(), 8U);
  EXPECT_EQ(c.variants.size(), 5U);
  EXPECT_EQ(c.dispersions.size(), 15U);
  EXPECT_EQ(c.default_controller, "ppc_nftsmc");
}

/// @p flown's gains and rates are @p rule's, to float rounding (the file holds decimals of the rule's numbers).
void expectRuleGains(const control::ControllerConfig& flown, const control::ControllerConfig& rule, bool bias,
                     bool k_rate, const char* variant) {
  for (unsigned ch = 0; ch < control::kChannelCount; ++ch) {
    EXPECT_FLOAT_EQ(flown.gains[ch].k_s, rule.gains[ch].k_s) << variant << " channel " << ch;
    EXPECT_FLOAT_EQ(flown.gains[ch].k_robust, rule.gains[ch].k_robust) << variant << " channel " << ch;
    EXPECT_FLOAT_EQ(flown.gains[ch].boundary, rule.gains[ch].boundary) << variant << " channel " << ch;
    EXPECT_EQ(flown.gains[ch].funnel.delta0, rule.gains[ch].funnel.delta0) << variant << " channel " << ch;
    EXPECT_EQ(flown.gains[ch].funnel.delta_inf, rule.gains[ch].funnel.delta_inf) << variant << " channel " << ch;
    EXPECT_FLOAT_EQ(flown.adaptation[ch].bias_rate, bias ? rule.adaptation[ch].bias_rate : 0.0F)
        << variant << " channel " << ch;
    EXPECT_FLOAT_EQ(flown.adaptation[ch].k_rate, k_rate ? rule.adaptation[ch].k_rate : 0.0F)
        << variant << " channel " << ch;
    EXPECT_FLOAT_EQ(flown.adaptation[ch].k_leak, rule.adaptation[ch].k_leak) << variant << " channel " << ch;
    if (bias) {
      EXPECT_GT(rule.adaptation[ch].bias_rate, 0.0F) << variant << " channel " << ch;
    }
    if (k_rate) {
      EXPECT_GT(rule.adaptation[ch].k_rate, 0.0F) << variant << " channel " << ch;
    }
  }
}

TEST_F(CampaignFile, TheDefaultCampaignsRobustVariantIsTheRuleOfTheFirmware) {
  // The numbers of [variants.ppc_robust] are control::robustVariant() of the vehicle's controller: one rule, which
  // the M4F benchmark costs and the scenario paper_robust.toml flies.
  const Campaign c = loadCampaign(kSourceDir / "sim_host/campaigns/paper_faults.toml");
  const sim::campaign::Draw d = drawRun(c, 0);
  const auto controller = [&](const char* kind) {
    return sim::campaign::loadMaterialized(c, sim::campaign::materialize(c, d, kind)).task.controller;
  };
  const control::ControllerConfig flown = controller("ppc_robust");
  const control::ControllerConfig paper = controller("ppc_nftsmc");
  const control::ControllerConfig rule = control::robustVariant(paper);
  expectRuleGains(flown, rule, true, true, "ppc_robust");
  EXPECT_EQ(flown.measured_heading, rule.measured_heading);
  EXPECT_FLOAT_EQ(flown.yaw_rebase_rad, rule.yaw_rebase_rad);
  EXPECT_EQ(flown.yaw_return_rad_s, rule.yaw_return_rad_s);
  EXPECT_EQ(flown.limits.accel_from_thrust, rule.limits.accel_from_thrust);
  EXPECT_FLOAT_EQ(flown.limits.thrust_reserve, rule.limits.thrust_reserve);
  // (a) and (b) alone are its parts: the variant's gains with one of its learning laws, nothing else, as
  // control::robustPart() builds them for the M4F benchmark.
  const control::ControllerConfig integral = controller("ppc_integral");
  const control::ControllerConfig adaptive = controller("ppc_adaptive");
  expectRuleGains(integral, rule, true, false, "ppc_integral");
  expectRuleGains(adaptive, rule, false, true, "ppc_adaptive");
  const control::ControllerConfig integral_rule = control::robustPart(paper, control::RobustPart::IntegralOnly);
  const control::ControllerConfig adaptive_rule = control::robustPart(paper, control::RobustPart::AdaptiveOnly);
  expectRuleGains(integral, integral_rule, true, false, "ppc_integral");
  expectRuleGains(adaptive, adaptive_rule, false, true, "ppc_adaptive");
  for (unsigned ch = 0; ch < control::kChannelCount; ++ch) {
    EXPECT_EQ(integral_rule.adaptation[ch].k_rate, 0.0F);
    EXPECT_EQ(adaptive_rule.adaptation[ch].bias_rate, 0.0F);
  }
  for (const control::ControllerConfig* part : {&integral, &adaptive, &integral_rule, &adaptive_rule}) {
    EXPECT_FALSE(part->measured_heading);
    EXPECT_FALSE(part->limits.accel_from_thrust);
    EXPECT_FLOAT_EQ(part->yaw_rebase_rad, paper.yaw_rebase_rad);
  }
}

TEST_F(CampaignFile, RunsOverrideTheFile) { EXPECT_EQ(load(campaignText(""), 17).runs, 17U); }

TEST_F(CampaignFile, TheLostBoundDefaultsToHalfAMetreAndMustNotBeNegative) {
  EXPECT_DOUBLE_EQ(load(campaignText("")).lost_rms_m, 0.5);
  EXPECT_DOUBLE_EQ(load(campaignText("", 4, "lost_rms_m = 0.2")).lost_rms_m, 0.2);
  EXPECT_THAT(refusal(campaignText("", 4, "lost_rms_m = -1.0")),
              HasSubstr("field 'campaign.lost_rms_m': value -1 is not allowed"));
  EXPECT_THAT(refusal(campaignText("", 4, "lost_rms_m = nan")), HasSubstr("field 'campaign.lost_rms_m'"));
}

TEST_F(CampaignFile, RefusesUnknownKeysZeroRunsAndUnknownControllers) {
  EXPECT_THAT(refusal(campaignText("", 4, "colour = 1")), HasSubstr("field 'campaign.colour': unknown key"));
  EXPECT_THAT(refusal(campaignText("[[dispersions]]\nfield = \"plant.mass_factor\"\nkind = \"uniform\"\nlow = 1.0\n"
                                   "high = 1.1\nmean = 3.0\n")),
              HasSubstr("field 'dispersions[0].mean': unknown key"));
  EXPECT_THAT(refusal(campaignText("", 0)), HasSubstr("field 'campaign.runs': value 0 is not allowed"));
  EXPECT_THAT(refusal(campaignText("", 4, "", "[\"lqr\"]")), HasSubstr("field 'campaign.controllers'"));
  EXPECT_THAT(refusal(campaignText("", 4, "", "[\"lqr\"]")), HasSubstr("lqr"));
  EXPECT_THAT(refusal(campaignText("[extra]\n")), HasSubstr("field 'extra': unknown key"));
}

TEST_F(CampaignFile, RefusesBoundsThatMakeTheScenarioInvalidNamingTheFieldAndTheValue) {
  const std::string efficiency = refusal(campaignText(
      "[[dispersions]]\nfield = \"faults[0].efficiency[1]\"\nkind = \"uniform\"\nlow = 0.5\nhigh = 1.2\n"));
  EXPECT_THAT(efficiency, HasSubstr("faults[0].efficiency[1]"));
  EXPECT_THAT(efficiency, HasSubstr("value 1.2"));
  EXPECT_THAT(efficiency, HasSubstr("[0, 1]"));
  const std::string mass = refusal(
      campaignText("[[dispersions]]\nfield = \"plant.mass_factor\"\nkind = \"uniform\"\nlow = -0.1\nhigh = 1.1\n"));
  EXPECT_THAT(mass, HasSubstr("plant.mass_factor"));
  EXPECT_THAT(mass, HasSubstr("value -0.1"));
  const std::string normal = refusal(
      campaignText("[[dispersions]]\nfield = \"plant.mass_factor\"\nkind = \"normal\"\nmean = 1.0\nsigma = 0.2\n"));
  EXPECT_THAT(normal, HasSubstr("value -0.2"));  // mean − 6σ: an unclipped normal's tail
}

TEST_F(CampaignFile, RefusesBadFieldsNamingThem) {
  auto uniform = [](const std::string& field) {
    return "[[dispersions]]\nfield = \"" + field + "\"\nkind = \"uniform\"\nlow = 0.0\nhigh = 1.0\n";
  };
  EXPECT_THAT(refusal(campaignText(uniform("faults[3].time_s"))), HasSubstr("past the end of 'faults'"));
  EXPECT_THAT(refusal(campaignText(uniform("outages[0].start_s"))), HasSubstr("'outages' does not exist"));
  EXPECT_THAT(refusal(campaignText(uniform("initial.position_m[0].x"))), HasSubstr("not a table"));
  EXPECT_THAT(refusal(campaignText(uniform("faults[0]x"))), HasSubstr("not a field path"));
  EXPECT_THAT(refusal(campaignText(uniform("plant.mass_factor") + uniform("plant.mass_factor"))),
              HasSubstr("disperses it already"));
  EXPECT_THAT(refusal(campaignText("[[dispersions]]\nfield = \"disturbances[0].start_s\"\nkind = \"same_as\"\n"
                                   "of = \"faults[0].time_s\"\n")),
              HasSubstr("field 'dispersions[0].of'"));
}

TEST_F(CampaignFile, ARunsDrawsDependOnTheMasterSeedAndItsIndexOnly) {
  const Campaign few = loadCampaign(kSmallCampaign);
  const Campaign many = loadCampaign(kSmallCampaign, 5000);
  for (std::uint64_t run = 0; run < few.runs; ++run) {
    const sim::campaign::Draw a = drawRun(few, run);
    const sim::campaign::Draw b = drawRun(many, run);
    EXPECT_EQ(a.seed, b.seed);
    EXPECT_EQ(a.values, b.values) << "run " << run;
  }
  // Distinct runs draw distinct values, and the tie holds.
  std::set<double> fault_times;
  for (std::uint64_t run = 0; run < 200; ++run) {
    const sim::campaign::Draw d = drawRun(many, run);
    fault_times.insert(std::get<double>(d.values[0]));
    EXPECT_EQ(d.values[1], d.values[0]);
    const double t = std::get<double>(d.values[0]);
    EXPECT_GE(t, 1.0);
    EXPECT_LT(t, 3.0);
  }
  EXPECT_EQ(fault_times.size(), 200U);
}

TEST_F(CampaignFile, RotorFaultsFailTheDrawnCountOfRotorsInsideTheBounds) {
  const Campaign c = loadCampaign(kSmallCampaign, 400);
  std::set<std::size_t> counts;
  std::set<std::size_t> failed_rotors;
  for (std::uint64_t run = 0; run < c.runs; ++run) {
    const sim::campaign::Draw d = drawRun(c, run);
    const auto& eff = std::get<std::vector<double>>(d.values[2]);
    ASSERT_EQ(eff.size(), 4U);
    std::size_t failed = 0;
    for (std::size_t i = 0; i < 4; ++i) {
      if (eff[i] != 1.0) {
        ++failed;
        failed_rotors.insert(i);
        EXPECT_GE(eff[i], 0.6);
        EXPECT_LT(eff[i], 0.9);
      }
    }
    counts.insert(failed);
  }
  EXPECT_EQ(counts, (std::set<std::size_t>{1, 2}));
  EXPECT_EQ(failed_rotors.size(), 4U);
}

TEST_F(CampaignFile, NormalDrawsAreClippedAndIntegerAndChoiceDrawsStayInTheirSets) {
  const Campaign c = load(campaignText(
      "[[dispersions]]\nfield = \"plant.mass_factor\"\nkind = \"normal\"\nmean = 1.0\nsigma = 0.5\nlow = 0.9\n"
      "high = 1.1\n"
      "[[dispersions]]\nfield = \"plant.model\"\nkind = \"choice\"\nvalues = [\"euler\", \"rigid_body\"]\n"
      "[[dispersions]]\nfield = \"scenario.plant_substeps\"\nkind = \"integer\"\nlow = 1\nhigh = 3\n"));
  std::set<std::string> models;
  std::set<std::int64_t> substeps;
  for (std::uint64_t run = 0; run < 300; ++run) {
    const sim::campaign::Draw d = drawRun(c, run);
    const double m = std::get<double>(d.values[0]);
    EXPECT_GE(m, 0.9);
    EXPECT_LE(m, 1.1);
    models.insert(std::get<std::string>(d.values[1]));
    substeps.insert(std::get<std::int64_t>(d.values[2]));
  }
  EXPECT_EQ(models, (std::set<std::string>{"euler", "rigid_body"}));
  EXPECT_EQ(substeps, (std::set<std::int64_t>{1, 2, 3}));
}

TEST_F(CampaignFile, EveryControllerFliesTheIdenticalDrawsOfARun) {
  const Campaign c = loadCampaign(kSmallCampaign);
  const sim::campaign::Draw d = drawRun(c, 3);
  const sim::Scenario a = sim::campaign::loadMaterialized(c, sim::campaign::materialize(c, d, "ppc_nftsmc"));
  const sim::Scenario b = sim::campaign::loadMaterialized(c, sim::campaign::materialize(c, d, "ppc_nftsmc"));
  EXPECT_EQ(a.faults.steps.front().time_s, std::get<double>(d.values[0]));
  EXPECT_EQ(a.disturbances.terms.front().start_s, std::get<double>(d.values[0]));
  EXPECT_EQ(a.plant.mass_kg, b.plant.mass_kg);
  EXPECT_EQ(a.initial.position, b.initial.position);
  // The materialized table differs between kinds only by [controller] kind.
  toml::table pid = sim::campaign::materialize(c, d, "pid_cascade");
  toml::table ppc = sim::campaign::materialize(c, d, "ppc_nftsmc");
  ASSERT_NE(pid["controller"].as_table(), nullptr);
  EXPECT_EQ(pid["controller"]["kind"].value_or(std::string()), "pid_cascade");
  pid.erase("controller");
  ppc.erase("controller");
  EXPECT_EQ(pid, ppc);
}

TEST_F(CampaignFile, TheMaterializedScenarioIsTheBaseWithTheDraws) {
  const Campaign c = loadCampaign(kSmallCampaign);
  const sim::campaign::Draw d = drawRun(c, 0);
  const sim::Scenario sc = sim::campaign::loadMaterialized(c, sim::campaign::materialize(c, d, "ppc_nftsmc"));
  const sim::Scenario base = sim::loadScenario(kShortScenario);
  EXPECT_DOUBLE_EQ(sc.plant.mass_kg, base.plant.mass_kg * std::get<double>(d.values[4]));
  EXPECT_DOUBLE_EQ(sc.initial.position.x(), std::get<double>(d.values[5]));
  EXPECT_EQ(sc.vehicle.name, base.vehicle.name);
  // The file variant and the in-memory one load the same scenario.
  const sim::Scenario again = sim::loadScenario(sim::parseTomlFile(kShortScenario.string()), kShortScenario);
  EXPECT_EQ(again.plant.mass_kg, base.plant.mass_kg);
  EXPECT_EQ(again.faults.steps.size(), base.faults.steps.size());
}

// ---- [variants]: a kind with settings of its own, flown on the same draws ----

const std::string kRobustVariant =
    "[variants.ppc_learning]\nkind = \"ppc_nftsmc\"\n[variants.ppc_learning.set]\n"
    "\"gains.roll.bias_rate\" = 156.25\n\"controller.measured_heading\" = true\n\"controller.yaw_rebase_rad\" = 1\n";

TEST_F(CampaignFile, AVariantFliesItsKindWithItsSettingsOnTheSameDraws) {
  const Campaign c =
      load(campaignText(kRobustVariant + "[[dispersions]]\nfield = \"plant.mass_factor\"\nkind = \"uniform\"\n"
                                         "low = 0.9\nhigh = 1.1\n",
                        4, "", "[\"ppc_nftsmc\", \"ppc_learning\"]"));
  ASSERT_EQ(c.variants.size(), 1U);
  EXPECT_EQ(c.variants[0].kind, "ppc_nftsmc");
  ASSERT_EQ(c.variants[0].set.size(), 3U);
  const sim::campaign::Draw d = drawRun(c, 2);
  const sim::Scenario paper = sim::campaign::loadMaterialized(c, sim::campaign::materialize(c, d, "ppc_nftsmc"));
  const sim::Scenario variant = sim::campaign::loadMaterialized(c, sim::campaign::materialize(c, d, "ppc_learning"));
  EXPECT_EQ(variant.plant.mass_kg, paper.plant.mass_kg) << "the same draw";
  EXPECT_EQ(variant.task.controller.kind, control::ControllerKind::PpcNftsmc);
  EXPECT_EQ(variant.task.controller.adaptation[control::kRoll].bias_rate, 156.25F);
  EXPECT_TRUE(variant.task.controller.measured_heading);
  EXPECT_EQ(variant.task.controller.yaw_rebase_rad, 1.0F);
  EXPECT_EQ(paper.task.controller.adaptation[control::kRoll].bias_rate, 0.0F);
  EXPECT_FALSE(paper.task.controller.measured_heading);
}

TEST_F(CampaignFile, RefusesBadVariantsNamingTheField) {
  auto flying = [](const std::string& variants, const std::string& controllers = "[\"ppc_nftsmc\", \"v\"]") {
    return campaignText(variants, 4, "", controllers);
  };
  EXPECT_THAT(refusal(flying("[variants.v]\nkind = \"lqr\"\n[variants.v.set]\n")),
              HasSubstr("field 'variants.v.kind'"));
  EXPECT_THAT(refusal(flying("[variants.v]\nkind = \"nftsmc\"\n")), HasSubstr("field 'variants.v.set': missing"));
  EXPECT_THAT(refusal(flying("[variants.v]\nkind = \"nftsmc\"\ncolour = 1\n[variants.v.set]\n")),
              HasSubstr("field 'variants.v.colour': unknown key"));
  EXPECT_THAT(refusal(flying("[variants.nftsmc]\nkind = \"nftsmc\"\n[variants.nftsmc.set]\n", "[\"nftsmc\"]")),
              HasSubstr("not a kind's name"));
  EXPECT_THAT(refusal(flying("[variants.V]\nkind = \"nftsmc\"\n[variants.V.set]\n", "[\"V\"]")),
              HasSubstr("field 'variants.V'"));
  EXPECT_THAT(refusal(flying("[variants.v]\nkind = \"nftsmc\"\n[variants.v.set]\n\"gains..x\" = 1\n")),
              HasSubstr("is not a field path"));
  EXPECT_THAT(refusal(flying("[variants.v]\nkind = \"nftsmc\"\n[variants.v.set]\n\"controller.kind\" = \"nftsmc\"\n")),
              HasSubstr("its own key, kind"));
  EXPECT_THAT(refusal(flying("[variants.v]\nkind = \"nftsmc\"\n[variants.v.set]\n\"gains.x.k_rate\" = [1, \"a\"]\n")),
              HasSubstr("wrong type"));
  EXPECT_THAT(refusal(flying("[variants.v]\nkind = \"nftsmc\"\n[variants.v.set]\n\"gains.x.k_rate\" = [1, 2]\n")),
              HasSubstr("gains.x.k_rate"));  // an array where the loader wants a number
  // A setting the loader refuses is refused at load, naming the variant and the field.
  const std::string refused =
      refusal(flying("[variants.v]\nkind = \"nftsmc\"\n[variants.v.set]\n\"gains.x.bias_rate\" = -1\n"));
  EXPECT_THAT(refused, HasSubstr("\"v\""));
  EXPECT_THAT(refused, HasSubstr("gains.x.bias_rate"));
  // A variant defined but not named in controllers is not flown; one named but not defined is unknown.
  EXPECT_EQ(load(flying(kRobustVariant, "[\"ppc_nftsmc\"]")).controllers.size(), 1U);
  EXPECT_THAT(refusal(flying("", "[\"ppc_nftsmc\", \"v\"]")), HasSubstr("field 'campaign.controllers'"));
}

}  // namespace
}  // namespace funnelfc::test
