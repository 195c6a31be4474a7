#include "powderdem/io/files.hpp"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace powderdem::io
