// Law file: round trip, absent tables, malformed files.
#include <gtest/gtest.h>
#include <H5Cpp.h>

#include <cmath>
#include <filesystem>
#include <optional>
#include <string>

#include "segflux/laws/law_set.hpp"

using namespace segflux::laws;
namespace fs = std::filesystem;

namespace {

// One file per test: ctest may run the tests of this executable in parallel.
std::string temp_path(const std::string& stem) {
  const fs::path dir = fs::path(SEGFLUX_BINARY_DIR) / "tests" / "laws" / "tmp";
  fs::create_directories(dir);
  const fs::path p = dir / (stem + ".h5");
  fs::remove(p);
  return p.string();
}

// Bitwise-equal vectors, NaN equal to NaN (the stderr of sampled nodes).
void expect_same(const std::vector<double>& a, const std::vector<double>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::isnan(a[i])) EXPECT_TRUE(std::isnan(b[i])) << what << "[" << i << "]";
    else EXPECT_EQ(a[i], b[i]) << what << "[" << i << "]";
  }
}

void expect_same(const Table& a, const Table& b) {
  EXPECT_EQ(a.name(), b.name());
  EXPECT_EQ(a.x_name(), b.x_name());
  expect_same(a.x(), b.x(), a.name() + ".x");
  expect_same(a.ratios(), b.ratios(), a.name() + ".ratio");
  expect_same(a.values(), b.values(), a.name() + ".value");
  expect_same(a.stderrs(), b.stderrs(), a.name() + ".stderr");
  EXPECT_EQ(a.counts(), b.counts());
  EXPECT_EQ(a.ratio_interpolation(), b.ratio_interpolation());
  EXPECT_EQ(a.ratio_independent(), b.ratio_independent());
}

std::string read_error(const std::string& path) {
  try {
    read_law_file(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no exception";
}

LawSet calibrated_like() {
  LawSet s;
  s.rheology.form = RheologyForm::jop;
  s.rheology.mu_2 = 0.62;
  s.rheology.I_0 = 0.28;
  s.rheology.mu_c_err = 0.004;
  s.F = Table("F", "mu", {0.3, 0.35, 0.45}, {1.0, 2.0, 4.0}, {1.2, 1.21, 1.22, 3, 2.9, 2.7, 2.6, 2.5, 2.45},
              {0.01, 0.01, 0.02, 0.1, 0.1, 0.2, 0.1, 0.05, 0.04}, {3, 3, 3, 4, 4, 4, 5, 5, 5},
              RatioInterpolation::log);
  s.diffusivity = Table("diffusivity", "I", {0.01, 0.1, 0.2}, {1.0}, {0.03, 0.04, 0.05}, {0.001, 0.002, 0.003},
                        {2, 2, 2}, RatioInterpolation::none, true);
  s.provisional = false;
  s.provisional_parts = "";
  s.provenance = {"campaign.toml", "segflux calibrate campaign.toml", "0.1.0", "2026-12-12T17:00:00Z"};
  return s;
}

}  // namespace

TEST(LawFile, RoundTripDefault) {
  const std::string p = temp_path("roundtrip_default");
  const LawSet& a = paper_law_set();
  write_law_file(p, a);
  EXPECT_FALSE(fs::exists(p + ".tmp"));
  const LawSet b = read_law_file(p);
  EXPECT_EQ(b.provisional, a.provisional);
  EXPECT_EQ(b.provisional_parts, a.provisional_parts);
  EXPECT_EQ(b.provenance.source, a.provenance.source);
  EXPECT_EQ(b.provenance.command, a.provenance.command);
  EXPECT_EQ(b.provenance.version, a.provenance.version);
  EXPECT_EQ(b.provenance.date, a.provenance.date);
  EXPECT_EQ(b.rheology.form, a.rheology.form);
  EXPECT_EQ(b.rheology.mu_c, a.rheology.mu_c);
  EXPECT_EQ(b.rheology.b, a.rheology.b);
  EXPECT_EQ(b.rheology.phi_c, a.rheology.phi_c);
  EXPECT_EQ(b.rheology.a_phi, a.rheology.a_phi);
  for (const char* name : {"F", "G", "drag", "diffusivity"}) expect_same(a.require(name), b.require(name));
  for (double mu : {0.28, 0.3, 0.3333, 0.39, 0.5, 0.55})
    for (double R : {1.0, 4.0}) {
      EXPECT_EQ(b.require("F")(mu, R), a.require("F")(mu, R));
      EXPECT_EQ(b.require("G")(mu, R), a.require("G")(mu, R));
    }
}

TEST(LawFile, RoundTripCalibratedLike) {
  const std::string p = temp_path("roundtrip_calibrated");
  const LawSet a = calibrated_like();
  write_law_file(p, a);
  const LawSet b = read_law_file(p);
  EXPECT_EQ(b.rheology.form, RheologyForm::jop);
  EXPECT_EQ(b.rheology.mu_2, 0.62);
  EXPECT_EQ(b.rheology.I_0, 0.28);
  EXPECT_EQ(b.rheology.mu_c_err, 0.004);
  EXPECT_FALSE(b.provisional);
  EXPECT_EQ(b.provenance.date, "2026-12-12T17:00:00Z");
  expect_same(*a.F, *b.F);
  expect_same(*a.diffusivity, *b.diffusivity);
  EXPECT_FALSE(b.G.has_value());
  EXPECT_FALSE(b.drag.has_value());
  EXPECT_EQ(b.require("F")(0.4, 3.0), a.require("F")(0.4, 3.0));
  EXPECT_EQ(b.require("F").stderr_at(0.4, 3.0), a.require("F").stderr_at(0.4, 3.0));
}

TEST(LawFile, FileWithoutGLoadsAndRequireNamesG) {
  const std::string p = temp_path("no_g");
  LawSet a = paper_law_set();
  a.G.reset();
  a.provenance.source = p;
  write_law_file(p, a);
  const LawSet b = read_law_file(p);
  EXPECT_TRUE(b.F.has_value());
  EXPECT_FALSE(b.G.has_value());
  try {
    b.require("G");
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no G table"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

TEST(LawFile, WrongFormatAttributeNamesFileAndAttribute) {
  const std::string p = temp_path("wrong_format");
  write_law_file(p, paper_law_set());
  {
    H5::H5File f(p, H5F_ACC_RDWR);
    f.removeAttr("format");
    const H5::StrType st(H5::PredType::C_S1, H5T_VARIABLE);
    f.createAttribute("format", st, H5::DataSpace(H5S_SCALAR)).write(st, std::string("something-else"));
  }
  const std::string m = read_error(p);
  EXPECT_NE(m.find(p), std::string::npos) << m;
  EXPECT_NE(m.find("/format"), std::string::npos) << m;
  EXPECT_NE(m.find("something-else"), std::string::npos) << m;
}

TEST(LawFile, MismatchedLengthsNameFileAndDataset) {
  const std::string p = temp_path("mismatched");
  write_law_file(p, paper_law_set());
  {
    H5::H5File f(p, H5F_ACC_RDWR);
    f.unlink("/F/value");
    const hsize_t dims[2] = {2, 5};
    const std::vector<double> v(10, 1.0);
    f.openGroup("F").createDataSet("value", H5::PredType::NATIVE_DOUBLE, H5::DataSpace(2, dims))
        .write(v.data(), H5::PredType::NATIVE_DOUBLE);
  }
  const std::string m = read_error(p);
  EXPECT_NE(m.find(p), std::string::npos) << m;
  EXPECT_NE(m.find("/F/value"), std::string::npos) << m;
  EXPECT_NE(m.find("2 x 5"), std::string::npos) << m;
  EXPECT_NE(m.find("2 x 271"), std::string::npos) << m;
}

TEST(LawFile, MissingDatasetAndMissingFile) {
  const std::string p = temp_path("missing_dataset");
  write_law_file(p, paper_law_set());
  {
    H5::H5File f(p, H5F_ACC_RDWR);
    f.unlink("/drag/count");
  }
  std::string m = read_error(p);
  EXPECT_NE(m.find(p), std::string::npos) << m;
  EXPECT_NE(m.find("/drag/count"), std::string::npos) << m;
  const std::string q = temp_path("does_not_exist");
  m = read_error(q);
  EXPECT_NE(m.find(q), std::string::npos) << m;
}

TEST(LawFile, NotAnHdf5FileNamesFile) {
  const std::string p = temp_path("garbage");
  { std::FILE* f = std::fopen(p.c_str(), "w"); std::fputs("not hdf5\n", f); std::fclose(f); }
  const std::string m = read_error(p);
  EXPECT_NE(m.find(p), std::string::npos) << m;
}

TEST(LawFile, UnwritableDirectoryNamesFile) {
  const std::string p = "/nonexistent-dir-segflux/laws.h5";
  try {
    write_law_file(p, paper_law_set());
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

// What each law means is checked when it is read: C_d > 0 and a > 0 at every node
// (F and G take either sign), naming the file, the group and the node.
TEST(LawFile, NonPositiveDragOrDiffusivityNamesTheNode) {
  for (const double bad : {0.0, -3.0}) {
    for (const std::string name : {"drag", "diffusivity"}) {
      LawSet s = paper_law_set();
      std::optional<Table>& t = name == "drag" ? s.drag : s.diffusivity;
      ASSERT_TRUE(t.has_value());
      std::vector<double> v = t->values();
      v[1] = bad;
      t = Table(t->name(), t->x_name(), t->x(), t->ratios(), v, t->stderrs(), t->counts(), t->ratio_interpolation(),
                t->ratio_independent());
      const std::string p = temp_path("nonpositive_" + name);
      write_law_file(p, s);
      const std::string m = read_error(p);
      EXPECT_EQ(m.rfind("law file " + p + ": /" + name + ": table " + name + ": value[ratio ", 0), 0u) << m;
      EXPECT_NE(m.find(name == "drag" ? "the drag coefficient C_d must be > 0" : "the diffusivity coefficient a must be > 0"),
                std::string::npos)
          << m;
    }
  }
  // negative F and G are laws (the forces point either way): a default set round-trips
  const std::string p = temp_path("signs_ok");
  write_law_file(p, default_law_set());
  EXPECT_NO_THROW(read_law_file(p));
}

// A table with no ratio row is named as such, not as a shape mismatch of /value.
TEST(LawFile, ZeroRatioRowsAreNamed) {
  const std::string p = temp_path("zero_rows");
  write_law_file(p, paper_law_set());
  {
    H5::H5File f(p, H5F_ACC_RDWR);
    H5::Group g = f.openGroup("F");
    const hsize_t nx = g.openDataSet("x").getSpace().getSimpleExtentNpoints();
    for (const char* d : {"ratio", "value", "stderr", "count"}) g.unlink(d);
    const hsize_t zero[1] = {0}, dims[2] = {0, nx};
    g.createDataSet("ratio", H5::PredType::NATIVE_DOUBLE, H5::DataSpace(1, zero));
    g.createDataSet("value", H5::PredType::NATIVE_DOUBLE, H5::DataSpace(2, dims));
    g.createDataSet("stderr", H5::PredType::NATIVE_DOUBLE, H5::DataSpace(2, dims));
    g.createDataSet("count", H5::PredType::NATIVE_INT, H5::DataSpace(2, dims));
  }
  EXPECT_EQ(read_error(p), "law file " + p + ": /F/ratio: is empty: a table needs at least one size-ratio row");
}
