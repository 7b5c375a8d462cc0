// Strict TOML reading: every error names the file, the line, the key and the value.
#include <gtest/gtest.h>

#include "segflux/common/config.hpp"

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
