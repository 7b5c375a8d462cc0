// Outputs appear under their final names only when the whole set is committed.
#include <gtest/gtest.h>

#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>

#include "segflux/common/output.hpp"
#include "segflux/common/process.hpp"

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

// A final name taken by a directory fails the commit before any rename: the files
// of the previous run stay as they were (all or nothing), whichever file it is.
TEST(Output, CommitIsAllOrNothingWhenAFinalNameIsADirectory) {
  const fs::path dir = fs::temp_directory_path() / "segflux_test_output_partial";
  for (const std::string taken : {"a.csv", "b.h5", "c.toml"}) {
    fs::remove_all(dir);
    fs::create_directories(dir);
    for (const std::string name : {"a.csv", "b.h5", "c.toml"})
      if (name != taken) std::ofstream(dir / name) << "previous\n";
    fs::create_directory(dir / taken);
    {
      segflux::common::OutputSet out(dir);
      for (const std::string name : {"a.csv", "b.h5", "c.toml"}) std::ofstream(out.temp_path(name)) << "new\n";
      try {
        out.commit();
        ADD_FAILURE() << "commit over the directory " << taken << " succeeded";
      } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("'" + (dir / taken).string() + "': it is a directory"), std::string::npos)
            << e.what();
      }
    }
    for (const std::string name : {"a.csv", "b.h5", "c.toml"}) {
      if (name == taken) {
        EXPECT_TRUE(fs::is_directory(dir / name));
        continue;
      }
      std::ifstream in(dir / name);
      std::string text;
      std::getline(in, text);
      EXPECT_EQ(text, "previous") << name << " was replaced although " << taken << " failed the commit";
    }
    // the temporaries are removed by the destructor of the failed set
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator{}), 3);
  }
  fs::remove_all(dir);
}

TEST(Output, RefusesADirectoryWhereNoFileCanBeCreated) {
  // /proc exists but takes no new files, even for root (a chmod 555 directory would not
  // stop root, who runs CI)
  try {
    segflux::common::OutputSet out("/proc");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'/proc' is not writable"), std::string::npos) << e.what();
  }
  EXPECT_THROW(segflux::common::require_writable_dir("/proc/self/segflux_no_such_dir"), std::runtime_error);
}

TEST(Output, RunIdsDiffer) {
  const fs::path dir = fs::temp_directory_path() / "segflux_test_output_id";
  fs::remove_all(dir);
  segflux::common::OutputSet a(dir), b(dir);
  EXPECT_NE(a.run_id(), b.run_id());
  EXPECT_FALSE(a.run_id().empty());
  fs::remove_all(dir);
}

// Two processes committing three-file sets into one directory at once: every set
// found there afterwards is one writer's whole set (before the directory lock, about
// 1 in 300 pairs of `segflux predict` left a mixture).
TEST(Output, ConcurrentCommitsNeverMixSets) {
  const fs::path dir = fs::temp_directory_path() / "segflux_test_output_race";
  fs::remove_all(dir);
  fs::create_directories(dir);
  auto write_set = [&](const std::string& tag) {
    segflux::common::OutputSet out(dir);
    for (const char* name : {"profile.csv", "profile.h5", "summary.toml"}) std::ofstream(out.temp_path(name)) << tag;
    out.commit();
  };
  auto read = [&](const char* name) {
    std::ifstream f(dir / name);
    std::string s;
    f >> s;
    return s;
  };
  for (int round = 0; round < 100; ++round) {
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      write_set("child" + std::to_string(round));
      ::_exit(0);
    }
    write_set("parent" + std::to_string(round));
    int st = 0;
    ::waitpid(child, &st, 0);
    ASSERT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0);
    const std::string a = read("profile.csv");
    EXPECT_EQ(read("profile.h5"), a) << "round " << round;
    EXPECT_EQ(read("summary.toml"), a) << "round " << round;
  }
  fs::remove_all(dir);
}

// A process started with kParentPidEnv = its parent's pid ends when that parent dies
// (how `segflux calibrate`'s DEM children end when calibrate is killed with SIGKILL).
TEST(Process, ChildDiesWithItsParent) {
  ASSERT_EQ(::prctl(PR_SET_CHILD_SUBREAPER, 1), 0);  // the orphan comes back to us
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t parent = ::fork();
  ASSERT_GE(parent, 0);
  if (parent == 0) {
    const pid_t child = ::fork();
    if (child == 0) {
      ::setenv(segflux::common::kParentPidEnv, std::to_string(::getppid()).c_str(), 1);
      segflux::common::die_with_parent();
      const pid_t me[2] = {::getpid(), ::getpid()};  // one for the parent, one for the test
      (void)!::write(ready[1], me, sizeof me);
      ::alarm(10);  // without the parent-death signal this ends by SIGALRM, and the test fails
      ::pause();
      ::_exit(0);
    }
    pid_t armed = 0;
    (void)!::read(ready[0], &armed, sizeof armed);
    ::_exit(0);  // the parent dies, as if killed
  }
  int st = 0;
  ASSERT_EQ(::waitpid(parent, &st, 0), parent);
  pid_t child = 0;
  ASSERT_EQ(::read(ready[0], &child, sizeof child), static_cast<ssize_t>(sizeof child));
  ASSERT_GT(child, 0);
  ASSERT_EQ(::waitpid(child, &st, 0), child);
  EXPECT_TRUE(WIFSIGNALED(st) && WTERMSIG(st) == SIGTERM) << "status " << st;
  ::prctl(PR_SET_CHILD_SUBREAPER, 0);
}
