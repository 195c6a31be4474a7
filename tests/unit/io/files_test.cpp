#include "powderdem/io/files.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "io_test_support.hpp"
#include "powderdem/io/checkpoint.hpp"
#include "powderdem/io/run_file.hpp"

namespace powderdem::io {
namespace {

namespace fs = std::filesystem;

std::string contents(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// A directory outside the one written into, and a file there that must stay as it is.
struct Outside {
  testing::ScratchDir dir;
  fs::path victim = dir / "victim";
  Outside() { std::ofstream(victim) << "precious"; }
  bool untouched() const {
    return contents(victim) == "precious" &&
           std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()) == 1;
  }
};

TEST(CreateDirectoriesBelow, MakesMissingDirectoriesAndAcceptsExistingOnes) {
  testing::ScratchDir root;
  EXPECT_EQ(create_directories_below(root.path(), "runs/a/checkpoints"),
            root / "runs/a/checkpoints");
  EXPECT_TRUE(fs::is_directory(root / "runs/a/checkpoints"));
  EXPECT_EQ(create_directories_below(root.path(), "runs/a"), root / "runs/a");
}

TEST(CreateDirectoriesBelow, RefusesLinksDanglingOrNotAndNamesThem) {
  testing::ScratchDir root;
  Outside outside;
  fs::create_directories(root / "runs");
  fs::create_directory_symlink(outside.dir.path(), root / "runs/linked");
  fs::create_symlink(outside.dir / "nowhere", root / "runs/dangling");
  for (const char* relative : {"runs/linked", "runs/linked/checkpoints", "runs/dangling/x"}) {
    SCOPED_TRACE(relative);
    try {
      create_directories_below(root.path(), relative);
      FAIL() << "expected LinkRefused";
    } catch (const LinkRefused& e) {
      EXPECT_NE(std::string(e.what()).find("is a symbolic link"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(outside.dir.path().string()), std::string::npos);
    }
  }
  EXPECT_TRUE(outside.untouched());
  EXPECT_FALSE(fs::exists(outside.dir / "nowhere"));
}

TEST(CreateDirectoriesBelow, RefusesAFileAndPathsThatClimb) {
  testing::ScratchDir root;
  std::ofstream(root / "file") << "x";
  EXPECT_THROW(create_directories_below(root.path(), "file/below"), std::runtime_error);
  EXPECT_THROW(create_directories_below(root.path(), "../escape"), std::invalid_argument);
  EXPECT_THROW(create_directories_below(root.path(), "/abs"), std::invalid_argument);
}

TEST(ReplaceFile, WritesThroughNoLink) {
  testing::ScratchDir dir;
  Outside outside;
  replace_file(dir / "a.json", "first");
  replace_file(dir / "a.json", "second");
  EXPECT_EQ(contents(dir / "a.json"), "second");
  EXPECT_FALSE(fs::exists(dir / "a.json.tmp"));
  // A link at the name is replaced by the file; one at the temporary name is refused.
  fs::create_symlink(outside.victim, dir / "b.json");
  replace_file(dir / "b.json", "new");
  EXPECT_FALSE(fs::is_symlink(dir / "b.json"));
  EXPECT_EQ(contents(dir / "b.json"), "new");
  fs::create_symlink(outside.victim, dir / "c.json.tmp");
  EXPECT_THROW(replace_file(dir / "c.json", "new"), LinkRefused);
  EXPECT_TRUE(outside.untouched());
}

TEST(RunFileAndCheckpoint, AreNotCreatedThroughALink) {
  testing::ScratchDir dir;
  Outside outside;
  fs::create_symlink(outside.victim, dir / "run.h5");
  EXPECT_THROW(RunFile(dir / "run.h5", "{}"), LinkRefused);
  fs::create_symlink(outside.victim, dir / "run.xdmf.tmp");
  fs::create_symlink(outside.victim, dir / "state.h5.partial");
  EXPECT_THROW(write_checkpoint(dir / "state.h5", "{}", StateArchive{}), LinkRefused);
  EXPECT_TRUE(outside.untouched());
}

// The room kept free past the end of a run file while it is written is given back when it closes.
TEST(NoSpace, AClosedRunFileKeepsNoRoomOnDisk) {
  testing::ScratchDir dir;
  {
    Simulation sim(testing::resting_spheres());
    RunFile run(dir / "run.h5", "{}");
    run.write_snapshot(sim);
    run.append_series(sim.diagnostics());
  }
  struct stat status {};
  ASSERT_EQ(::stat((dir / "run.h5").c_str(), &status), 0);
  EXPECT_LE(status.st_blocks * 512, status.st_size + (64 << 10));
}

// In a child process under a file size limit (SIGXFSZ ignored, so writes past it fail with
// EFBIG instead of killing the process): what no longer fits is refused with NoSpace before
// HDF5 writes any of it, and the run file still records the failure and closes cleanly.
TEST(NoSpace, WritesThatDoNotFitAreRefusedBeforeHdf5StartsThem) {
  testing::ScratchDir dir;
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    int outcome = 10;
    try {
      ::signal(SIGXFSZ, SIG_IGN);
      const rlimit limit{2 << 20, 2 << 20};
      ::setrlimit(RLIMIT_FSIZE, &limit);
      StateArchive large;
      large.reals["big"] = std::vector<double>(1 << 19);  // 4 MiB
      try {
        write_checkpoint(dir / "state.h5", "{}", large);
      } catch (const NoSpace&) {
        outcome = 20;
      }
      Simulation sim(testing::resting_spheres());
      RunFile run(dir / "run.h5", "{}");
      run.write_snapshot(sim);
      try {
        for (int k = 0; k < 100'000; ++k) run.append_series(sim.diagnostics());
      } catch (const NoSpace&) {
        run.record_event(sim.time_s(), "failure", "full");
        outcome = 30;
      }
    } catch (...) {
      outcome = 40;
    }
    ::_exit(outcome == 30 && !fs::exists(dir / "state.h5.partial") ? 0 : outcome);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "the writer died of signal " << WTERMSIG(status);
  ASSERT_EQ(WEXITSTATUS(status), 0);
  const testing::H5Object file = testing::open_read_only(dir / "run.h5");
  EXPECT_EQ(testing::read_strings(file.get(), "/events/text"), std::vector<std::string>{"full"});
  EXPECT_EQ(testing::scalar_attribute<std::int64_t>(file.get(), "/snapshots", "committed"), 1);
  EXPECT_GT(testing::scalar_attribute<std::int64_t>(file.get(), "/series", "committed"), 10);
}

}  // namespace
}  // namespace powderdem::io
