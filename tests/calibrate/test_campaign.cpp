// Campaign files: sweeps → runs, stable names, strict errors.
#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "segflux/calibrate/campaign.hpp"
#include "segflux/common/config.hpp"

using namespace segflux::calibrate;

namespace {
const char* kCampaign = R"(
[campaign]
name = "t"
threads_per_run = 1

[fit]
estimator = "contact"
mu_bins = [0.28, 0.32, 0.36, 0.40]

[base]
seed = 1
[base.cell]
P0 = 1600
V = 2.5
[base.run]
measure_strain = 2.0

[[sweep]]
name = "rheo"
experiment = "rheology"
[sweep.vary]
cell.P0 = [1000, 2000, 4000]
cell.V = [1.0, 2.5]

[[sweep]]
name = "incl"
experiment = "segregation"
[sweep.set]
intruder.diameter_d = 4.0
[sweep.vary]
g = [7.5]
theta_deg = [0, 45, 90]
)";
std::string with(const std::string& extra) { return std::string(kCampaign) + extra; }
std::string error_of(const std::string& text) {
  try {
    parse_campaign(text, "c.toml");
  } catch (const segflux::common::ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Campaign, CartesianProductAndGravityByAngle) {
  const Campaign c = parse_campaign(kCampaign, "c.toml");
  ASSERT_EQ(c.runs.size(), 6u + 3u);
  EXPECT_EQ(c.fit.estimator, Estimator::contact);
  std::set<std::string> names;
  for (const auto& r : c.runs) names.insert(r.name);
  EXPECT_EQ(names.size(), c.runs.size());
  // the base is passed through and the varied value set
  const RunSpec& r0 = c.runs[0];
  EXPECT_EQ(r0.experiment, "rheology");
  EXPECT_EQ(r0.table["experiment"].value<std::string>(), "rheology");
  EXPECT_EQ(r0.table.at_path("run.measure_strain").value<double>(), 2.0);
  EXPECT_NE(r0.name.find("rheo_P0="), std::string::npos) << r0.name;
  // θ = 0: straight down, exactly; 90°: along +x, exactly; 45°: both
  std::vector<std::pair<double, double>> g;
  for (const auto& r : c.runs)
    if (r.sweep == "incl") {
      const auto* a = r.table.at_path("cell.gravity").as_array();
      g.emplace_back(*a->get(0)->value<double>(), *a->get(1)->value<double>());
      EXPECT_EQ(r.table.at_path("intruder.diameter_d").value<double>(), 4.0);
    }
  ASSERT_EQ(g.size(), 3u);
  EXPECT_EQ(g[0].first, 0.0);
  EXPECT_EQ(g[0].second, -7.5);
  EXPECT_NEAR(g[1].first, 7.5 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(g[1].second, -7.5 / std::sqrt(2.0), 1e-12);
  EXPECT_EQ(g[2].first, 7.5);
  EXPECT_EQ(g[2].second, 0.0);
}

TEST(Campaign, NamesAreStableAndFollowTheContent) {
  const Campaign a = parse_campaign(kCampaign, "c.toml"), b = parse_campaign(kCampaign, "other-name.toml");
  for (std::size_t i = 0; i < a.runs.size(); ++i) EXPECT_EQ(a.runs[i].name, b.runs[i].name);
  std::string changed = kCampaign;
  changed.replace(changed.find("measure_strain = 2.0"), 20, "measure_strain = 3.0");
  const Campaign c = parse_campaign(changed, "c.toml");
  for (std::size_t i = 0; i < a.runs.size(); ++i) EXPECT_NE(a.runs[i].name, c.runs[i].name);
}

TEST(Campaign, ErrorsNameFileLineKeyAndValue) {
  std::string e = error_of(with("\n[[sweep]]\nname = \"x\"\nexperiment = \"drag\"\nspeed = 3\n"));
  EXPECT_NE(e.find("c.toml:"), std::string::npos) << e;
  EXPECT_NE(e.find("sweep[2].speed"), std::string::npos) << e;
  e = error_of(with("\n[[sweep]]\nname = \"y\"\nexperiment = \"drag\"\n[sweep.vary]\ncell.P0 = 1000\n"));
  EXPECT_NE(e.find("sweep[2].vary.cell.P0' = 1000"), std::string::npos) << e;
  EXPECT_NE(e.find("must be an array"), std::string::npos) << e;
  e = error_of(with("\n[[sweep]]\nname = \"z\"\nexperiment = \"drag\"\n[sweep.vary]\ng = [1.0]\n"));
  EXPECT_NE(e.find("theta_deg"), std::string::npos) << e;
  e = error_of(with("\n[[sweep]]\nname = \"rheo\"\nexperiment = \"drag\"\n"));
  EXPECT_NE(e.find("two sweeps have this name"), std::string::npos) << e;
  e = error_of(with("\n[[sweep]]\nname = \"w\"\nexperiment = \"shear\"\n"));
  EXPECT_NE(e.find("\"shear\""), std::string::npos) << e;
  e = error_of(std::string(kCampaign) + "\n[extra]\nx = 1\n");
  EXPECT_NE(e.find("unknown key 'extra"), std::string::npos) << e;
  e = error_of(with("\n[[sweep]]\nname = \"dup\"\nexperiment = \"rheology\"\n[sweep.vary]\ncell.P0 = [1000, 1000]\n"));
  EXPECT_NE(e.find("repeats run"), std::string::npos) << e;
  std::string bad_fit = kCampaign;
  bad_fit.replace(bad_fit.find("mu_bins = [0.28, 0.32, 0.36, 0.40]"), 34, "mu_bins = [0.28, 0.26, 0.36]");
  e = error_of(bad_fit);
  EXPECT_NE(e.find("fit.mu_bins"), std::string::npos) << e;
  EXPECT_NE(error_of("[base]\nexperiment = \"drag\"\n[[sweep]]\nname = \"a\"\nexperiment = \"drag\"\n").find(
                "base.experiment"),
            std::string::npos);
}

TEST(Campaign, FitOptions) {
  std::string t = kCampaign;
  t.replace(t.find("estimator = \"contact\""), 21,
            "estimator = \"mean\"\ngradients = \"balance\"\nrheology_mu = \"bulk\"\nrheology = \"jop\"\n"
            "ratio_interpolation = \"log\"\nI_range = [0.01, 0.2]");
  const Campaign c = parse_campaign(t, "c.toml");
  EXPECT_EQ(c.fit.estimator, Estimator::mean);
  EXPECT_EQ(c.fit.gradients, Gradients::balance);
  EXPECT_TRUE(c.fit.rheology_mu_bulk);
  EXPECT_EQ(c.fit.rheology_form, segflux::laws::RheologyForm::jop);
  EXPECT_EQ(c.fit.ratio_interpolation, segflux::laws::RatioInterpolation::log);
  EXPECT_DOUBLE_EQ(c.fit.I_min, 0.01);
  EXPECT_DOUBLE_EQ(c.fit.I_max, 0.2);
  const Campaign d = parse_campaign(kCampaign, "c.toml");  // defaults
  EXPECT_EQ(d.fit.gradients, Gradients::measured);
  EXPECT_FALSE(d.fit.rheology_mu_bulk);
  std::string bad = kCampaign;
  bad.replace(bad.find("estimator = \"contact\""), 21, "gradients = \"local\"");
  EXPECT_NE(error_of(bad).find("fit.gradients"), std::string::npos) << error_of(bad);
}

TEST(Campaign, EdgeExtensionIsNoLongerSupported) {
  for (const char* key : {"extend_mu = [0.26, 0.56]", "extend_I = [0.0, 0.25]"}) {
    try {
      parse_campaign(std::string("[fit]\n") + key + "\n[[sweep]]\nname = \"r\"\nexperiment = \"rheology\"\n[sweep.vary]\ncell.V = [1.0]\n",
                     "c.toml");
      FAIL() << key;
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find("no longer supported: tables cover only what is measured"), std::string::npos)
          << e.what();
      EXPECT_NE(std::string(e.what()).find(std::string(key).substr(0, 8)), std::string::npos) << e.what();
    }
  }
}

TEST(Campaign, CoverRangesAndDragPull) {
  const std::string sweep = "[[sweep]]\nname = \"r\"\nexperiment = \"rheology\"\n[sweep.vary]\ncell.V = [1.0]\n";
  const Campaign c = parse_campaign("[fit]\ncover_G = [0.27, 0.49]\ncover_drag = [0.001, 0.2]\ndrag_max_pull = 0.08\n" + sweep,
                                    "c.toml");
  EXPECT_DOUBLE_EQ(c.fit.cover_G[0], 0.27);
  EXPECT_DOUBLE_EQ(c.fit.cover_G[1], 0.49);
  EXPECT_DOUBLE_EQ(c.fit.cover_drag[1], 0.2);
  EXPECT_DOUBLE_EQ(c.fit.cover_F[1], 0.0);  // not asked: no requirement
  EXPECT_DOUBLE_EQ(c.fit.drag_max_pull, 0.08);
  for (const char* bad : {"cover_F = [0.4, 0.3]", "cover_diffusivity = [-0.1, 0.2]", "cover_G = [0.3]"}) {
    try {
      parse_campaign(std::string("[fit]\n") + bad + "\n" + sweep, "c.toml");
      FAIL() << bad;
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(std::string(bad).substr(0, 7)), std::string::npos) << e.what();
    }
  }
}
