// scenes::SceneTraits: one name per SceneParams type (in its order), each type's
// table read through common::Section (every key used, errors naming file:line)
// and echoed as used.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <variant>

#include "segflux/common/config.hpp"
#include "segflux/scenes/traits.hpp"

namespace {

using namespace segflux;
namespace fs = std::filesystem;

// Read the table [kind] of `text` the way `segflux predict` does, and finish.
scenes::SceneParams read(const std::string& kind, const std::string& text, const fs::path& base = ".") {
  const common::Document doc = common::Document::parse(text, "t.toml");
  scenes::SceneParams p = scenes::read_scene_params(kind, doc.root().table(kind), base);
  doc.finish();
  return p;
}

std::string error_of(const std::string& kind, const std::string& text) {
  try {
    (void)read(kind, text);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "no error";
}

TEST(SceneTraits, NamesInTheOrderOfSceneParams) {
  EXPECT_EQ(scenes::scene_names(), (std::vector<std::string>{"plane_shear", "chute", "vertical_chute", "profile"}));
  EXPECT_EQ(scenes::scene_kind(scenes::PlaneShear{}), scenes::SceneTraits<scenes::PlaneShear>::name);
  EXPECT_EQ(scenes::scene_kind(scenes::UserProfile{}), "profile");
}

TEST(SceneTraits, PlaneShearReadAndEcho) {
  const auto p = std::get<scenes::PlaneShear>(read("plane_shear", "[plane_shear]\nh = 0.05\nP0 = 1000\nV = 2\ng = [1.5, -7.5]\n"));
  EXPECT_EQ(p.h, 0.05);
  EXPECT_EQ(p.P0, 1000.0);
  EXPECT_EQ(p.V, 2.0);
  EXPECT_EQ(p.gx, 1.5);
  EXPECT_EQ(p.gz, -7.5);
  const toml::table e = scenes::echo_scene_params(p);
  EXPECT_EQ(e.size(), 4u);
  EXPECT_EQ(e["h"].value<double>(), 0.05);
  EXPECT_EQ(e["g"][0].value<double>(), 1.5);
  EXPECT_EQ(e["g"][1].value<double>(), -7.5);
}

TEST(SceneTraits, ChuteDefaultGravityEchoed) {
  const auto p = std::get<scenes::Chute>(read("chute", "[chute]\nh = 0.03\ntheta_deg = 22\n"));
  EXPECT_EQ(p.g, 9.81);
  const toml::table e = scenes::echo_scene_params(p);
  EXPECT_EQ(e["g"].value<double>(), 9.81);
  EXPECT_EQ(e["theta_deg"].value<double>(), 22.0);
  EXPECT_EQ(error_of("chute", "[chute]\nh = 0.03\ntheta_deg = 95\n"),
            "t.toml:3: key 'chute.theta_deg' = 95: must be below 90");
}

TEST(SceneTraits, VerticalChuteRejectsZeroGravity) {
  const auto p = std::get<scenes::VerticalChute>(read("vertical_chute", "[vertical_chute]\nW = 0.06\nP_wall = 1200\ng = -9.81\n"));
  EXPECT_EQ(p.g, -9.81);
  EXPECT_EQ(scenes::echo_scene_params(p)["P_wall"].value<double>(), 1200.0);
  EXPECT_EQ(error_of("vertical_chute", "[vertical_chute]\nW = 0.06\nP_wall = 1200\ng = 0\n"),
            "t.toml:4: key 'vertical_chute.g' = 0: must be non-zero (gravity along x drives the flow)");
}

TEST(SceneTraits, ProfileResolvesItsFileAgainstTheSceneFolder) {
  const fs::path dir = fs::temp_directory_path() / "segflux_test_traits";
  fs::create_directories(dir);
  std::ofstream(dir / "p.csv") << "z,P,tau,gammadot\n0,2000,800,10\n0.01,1900,800,10\n0.02,1800,800,10\n";
  const auto p = std::get<scenes::UserProfile>(read("profile", "[profile]\nfile = \"p.csv\"\ngz = -9.81\n", dir));
  EXPECT_EQ(p.source, (dir / "p.csv").string());
  EXPECT_EQ(p.z.size(), 3u);
  const toml::table e = scenes::echo_scene_params(p);
  EXPECT_EQ(e["file"].value<std::string>(), (dir / "p.csv").string());
  EXPECT_EQ(e["gz"].value<double>(), -9.81);
  fs::remove_all(dir);
}

TEST(SceneTraits, UnusedAndUnknownKeysAreErrors) {
  EXPECT_EQ(error_of("chute", "[chute]\nh = 0.03\ntheta_deg = 22\nV = 1\n"),
            "t.toml:4: unknown key 'chute.V' = 1 (not used by this table [chute])");
  EXPECT_THROW((void)scenes::read_scene_params("spiral", common::Document::parse("[spiral]\n", "t.toml").root().table("spiral"), "."),
               std::invalid_argument);
}

// Magnitudes no granular flow has are refused where they are read, naming the key
// (scenes/bounds.hpp), instead of overflowing later as P = inf or tau_h = nan.
TEST(SceneTraits, MagnitudesBeyondPhysicsAreRefusedWithTheirKey) {
  EXPECT_EQ(error_of("plane_shear", "[plane_shear]\nh = 0.05\nP0 = 1e308\nV = 2\ng = [0, -9.81]\n"),
            "t.toml:3: key 'plane_shear.P0' = 1e+308: |value| > 1e+10: no dense granular flow has such a pressure "
            "(bound in scenes/bounds.hpp)");
  EXPECT_NE(error_of("chute", "[chute]\nh = 1e308\ntheta_deg = 22\n").find("t.toml:2: key 'chute.h' = 1e+308: |value| > 10000"),
            std::string::npos);
  EXPECT_NE(error_of("chute", "[chute]\nh = 0.03\ntheta_deg = 22\ng = 1e308\n").find("key 'chute.g' = 1e+308"),
            std::string::npos);
  EXPECT_NE(error_of("vertical_chute", "[vertical_chute]\nW = 0.06\nP_wall = 1e11\n").find("key 'vertical_chute.P_wall'"),
            std::string::npos);
  // the bounds are far from any real input: a 1 km thick layer at 1 GPa is read
  EXPECT_NO_THROW(read("plane_shear", "[plane_shear]\nh = 1000\nP0 = 1e9\nV = 100\ng = [0, -9.81]\n"));
}

// Every key naming a file refuses the empty string (it would name the scene's folder).
TEST(SceneTraits, ProfileFileMustNotBeEmpty) {
  EXPECT_EQ(error_of("profile", "[profile]\nfile = \"\"\ngz = -9.81\n").rfind("t.toml:2: key 'profile.file' = \"\": must name a file", 0),
            0u);
}

}  // namespace
