// Outputs appear under their final names only when the whole set is committed.
#include <gtest/gtest.h>

#include <fstream>

#include "segflux/common/output.hpp"

namespace fs = std::filesystem;

TEST(Output, NothingVisibleWithoutCommit) {
  const fs::path dir = fs::temp_directory_path() / "segflux_test_output_a";
  fs::remove_all(dir);
  {
    segflux::common::OutputSet out(dir);
    std::ofstream(out.temp_path("profile.csv")) << "z,c\n";
    EXPECT_FALSE(fs::exists(out.final_path("profile.csv")));
  }  // destroyed without commit: a failed run
  EXPECT_TRUE(fs::is_empty(dir));
  fs::remove_all(dir);
}

TEST(Output, CommitRenamesEveryFile) {
  const fs::path dir = fs::temp_directory_path() / "segflux_test_output_b";
  fs::remove_all(dir);
  {
    segflux::common::OutputSet out(dir);
    std::ofstream(out.temp_path("a.csv")) << "1\n";
    std::ofstream(out.temp_path("b.toml")) << "x = 1\n";
    out.commit();
  }
  EXPECT_TRUE(fs::exists(dir / "a.csv"));
  EXPECT_TRUE(fs::exists(dir / "b.toml"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator{}), 2);
  fs::remove_all(dir);
}
