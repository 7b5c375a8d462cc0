// Strict TOML reading: every error names the file, the line, the key and the value.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>

#include "segflux/common/config.hpp"
#include "segflux/common/format.hpp"

using segflux::common::ConfigError;
using segflux::common::Document;

namespace {
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Config, ReadsValuesAndDefaults) {
  auto doc = Document::parse("a = 1\nb = 2.5\n[t]\nname = \"x\"\nv = [1, 2.0]\n", "s.toml");
  auto r = doc.root();
  EXPECT_DOUBLE_EQ(r.number("a"), 1.0);
  EXPECT_DOUBLE_EQ(r.positive("b"), 2.5);
  EXPECT_DOUBLE_EQ(r.number("missing", 7.0), 7.0);
  auto t = r.table("t");
  EXPECT_EQ(t.choice("name", {"x", "y"}), "x");
  EXPECT_EQ(t.numbers("v", 2), (std::vector<double>{1.0, 2.0}));
  EXPECT_NO_THROW(doc.finish());
}

TEST(Config, UnknownKeyIsAnErrorWithItsLine) {
  auto doc = Document::parse("a = 1\n[t]\nused = 2\nstray = 3\n", "s.toml");
  auto r = doc.root();
  r.number("a");
  r.table("t").number("used");
  const std::string msg = error_of([&] { doc.finish(); });
  EXPECT_NE(msg.find("s.toml:4"), std::string::npos) << msg;
  EXPECT_NE(msg.find("t.stray"), std::string::npos) << msg;
  EXPECT_NE(msg.find("3"), std::string::npos) << msg;
}

TEST(Config, UnreadTableIsAnError) {
  auto doc = Document::parse("a = 1\n[chute]\ntheta = 20\n", "s.toml");
  doc.root().number("a");
  EXPECT_NE(error_of([&] { doc.finish(); }).find("'chute'"), std::string::npos);
}

TEST(Config, BadValuesNameKeyLineAndValue) {
  auto doc = Document::parse("[g]\nP0 = -3\ns = \"abc\"\nk = \"z\"\nn = nan\n", "s.toml");
  auto g = doc.root().table("g");
  std::string m = error_of([&] { g.positive("P0"); });
  EXPECT_NE(m.find("s.toml:2: key 'g.P0' = -3: must be > 0"), std::string::npos) << m;
  m = error_of([&] { g.number("s"); });
  EXPECT_NE(m.find("must be a number"), std::string::npos) << m;
  m = error_of([&] { g.choice("k", {"a", "b"}); });
  EXPECT_NE(m.find("one of: a, b"), std::string::npos) << m;
  m = error_of([&] { g.number("n"); });
  EXPECT_NE(m.find("finite"), std::string::npos) << m;
  m = error_of([&] { g.number("absent"); });
  EXPECT_NE(m.find("missing required key 'g.absent'"), std::string::npos) << m;
}

TEST(Config, SyntaxErrorNamesLineAndColumn) {
  const std::string m = error_of([] { Document::parse("a = 1\nb = = 2\n", "bad.toml"); });
  EXPECT_EQ(m.rfind("bad.toml:2:", 0), 0u) << m;
}

// Every echo of input text is made visible and bounded (common::visible).
TEST(Config, EchoedStringsAreVisibleAndBounded) {
  using segflux::common::visible;
  EXPECT_EQ(visible(std::string("a\0b", 3)), "a\\x00b");
  EXPECT_EQ(visible("\xEF\xBB\xBFz"), "\\u{FEFF}z");
  EXPECT_EQ(visible("\xFF\xFE\x01,"), "\\xFF\\xFE\\x01,");
  EXPECT_EQ(visible("\xC2\x85"), "\\xC2\\x85");  // a C1 control (NEL) is not printed raw
  EXPECT_EQ(visible("γ̇ é"), "γ̇ é");             // letters stay as they are
  EXPECT_EQ(visible(std::string(100, 'x')), std::string(60, 'x') + "\u2026");
  EXPECT_EQ(segflux::common::visible_path(std::string(100, 'x')), std::string(100, 'x'));
  const auto doc = Document::parse("name = \"a\\u0000b\"\n", "s.toml");
  const std::string e = error_of([&] { doc.root().number("name"); });
  EXPECT_NE(e.find("key 'name' = \"a\\x00b\": must be a number"), std::string::npos) << e;
}

// Every string key naming a file: an empty string is refused with its key and line.
TEST(Config, FilenameKeysRefuseEmptyStrings) {
  const auto doc = Document::parse("[laws]\nfile = \"\"\n", "scene.toml");
  const std::string e = error_of([&] { doc.root().table("laws").filename("file"); });
  EXPECT_NE(e.find("scene.toml:2: key 'laws.file' = \"\": must name a file"), std::string::npos) << e;
  const auto ok = Document::parse("file = \"laws.h5\"\n", "scene.toml");
  EXPECT_EQ(ok.root().filename("file"), "laws.h5");
}

TEST(Config, LoadingADirectorySaysSo) {
  const auto dir = std::filesystem::temp_directory_path() / "segflux_test_config_dir";
  std::filesystem::create_directories(dir);
  const std::string e = error_of([&] { Document::load(dir.string()); });
  EXPECT_NE(e.find(dir.string() + ": is a directory"), std::string::npos) << e;
  std::filesystem::remove_all(dir);
}
