// Temporary files, report sets and the folder lock (suites `TemporaryFiles`,
// `FolderLock`; issue 17). Every run used to write NAME.tmp, opened with
// truncation: concurrent runs interleaved their files, and a symlink at
// NAME.tmp was followed (its target overwritten). Now each temporary name is
// unique (NAME.<pid>.<random>.tmp) and created with O_EXCL | O_NOFOLLOW, a
// set of files is renamed into place only once all are written, and one run
// at a time holds a folder.
#include <unistd.h>

#include <algorithm>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "../support/scratch.hpp"
#include "sootfit/core/atomic_file.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/core/folder_lock.hpp"

namespace {

namespace fs = std::filesystem;
using sootfit::test::file_names;
using sootfit::test::ScratchDir;
using sootfit::test::slurp;
using sootfit::test::write_text;

TEST(TemporaryFiles, NamesAreUniquePerCallAndCarryThePid) {
  const ScratchDir dir("temporary_names");
  const std::string target = (dir / "report.json").string();
  const std::regex pattern(std::regex_replace(target, std::regex(R"([.^$|()\[\]{}*+?\\])"), R"(\$&)") + "\\." +
                           std::to_string(::getpid()) + "\\.[0-9a-f]{16}\\.tmp");
  std::set<std::string> names;
  for (int k = 0; k < 100; ++k) {
    const std::string name = sootfit::create_temporary_file(target);
    EXPECT_TRUE(std::regex_match(name, pattern)) << name;
    EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(name))) << name;
    names.insert(name);
  }
  EXPECT_EQ(names.size(), 100u);
}

// A symlink at the old temporary name NAME.tmp (or anywhere else) is never
// followed: its target keeps its content, and NAME becomes a regular file.
TEST(TemporaryFiles, ASymlinkAtTheTemporaryNameIsNotFollowed) {
  const ScratchDir dir("temporary_symlink");
  write_text(dir / "victim", "precious\n");
  fs::create_symlink(dir / "victim", dir / "curve.csv.tmp");
  sootfit::write_file_atomic((dir / "curve.csv").string(), "new content\n");
  EXPECT_EQ(slurp(dir / "victim"), "precious\n");
  EXPECT_EQ(slurp(dir / "curve.csv"), "new content\n");
  EXPECT_FALSE(fs::is_symlink(dir / "curve.csv"));
  EXPECT_EQ(file_names(dir.path()), (std::set<std::string>{"victim", "curve.csv.tmp", "curve.csv"}));
}

// Eight writers of one file at once: the file is always one of them whole.
TEST(TemporaryFiles, ConcurrentWritersNeverInterleave) {
  const ScratchDir dir("temporary_concurrent");
  const std::string target = (dir / "curve.csv").string();
  std::vector<std::string> contents;
  for (int w = 0; w < 8; ++w) contents.push_back(std::string(200000, static_cast<char>('a' + w)) + "\n");
  for (int round = 0; round < 5; ++round) {
    std::vector<std::thread> writers;
    for (const std::string& c : contents) writers.emplace_back([&] { sootfit::write_file_atomic(target, c); });
    for (std::thread& t : writers) t.join();
    const std::string now = slurp(target);
    EXPECT_NE(std::find(contents.begin(), contents.end(), now), contents.end()) << "an interleaved file";
  }
  EXPECT_EQ(file_names(dir.path()), std::set<std::string>{"curve.csv"}) << "a temporary file is left";
}

// A set is renamed in the order given; a target given no file is removed; a
// set that is not committed leaves the earlier files and no temporary.
TEST(TemporaryFiles, PendingFilesAreRenamedTogether) {
  const ScratchDir dir("pending_files");
  write_text(dir / "a", "old a\n");
  write_text(dir / "b", "old b\n");
  write_text(dir / "stale.png", "old plot\n");
  {
    sootfit::PendingFiles set;
    set.add(sootfit::write_temporary((dir / "a").string(), [](std::ostream& o) { o << "new a\n"; }), (dir / "a").string());
    set.add(sootfit::write_temporary((dir / "b").string(), [](std::ostream& o) { o << "new b\n"; }), (dir / "b").string());
    EXPECT_EQ(slurp(dir / "a"), "old a\n") << "nothing is in place before commit";
  }  // not committed
  EXPECT_EQ(slurp(dir / "a"), "old a\n");
  EXPECT_EQ(file_names(dir.path()), (std::set<std::string>{"a", "b", "stale.png"}));

  sootfit::PendingFiles set;
  set.add(sootfit::write_temporary((dir / "a").string(), [](std::ostream& o) { o << "new a\n"; }), (dir / "a").string());
  set.add("", (dir / "stale.png").string());
  set.commit();
  EXPECT_EQ(slurp(dir / "a"), "new a\n");
  EXPECT_EQ(file_names(dir.path()), (std::set<std::string>{"a", "b"}));
}

// A second lock of the folder, even from the same process (flock locks
// belong to the open file), is refused naming the folder and the pid.
TEST(FolderLock, ASecondWriterIsRefusedNamingTheFolderAndThePid) {
  const ScratchDir dir("folder_lock");
  const std::string folder = (dir / "out").string();
  fs::create_directories(folder);
  {
    const sootfit::FolderLock first(folder);
    EXPECT_EQ(slurp(fs::path(folder) / ".sootfit.lock"), std::to_string(::getpid()) + "\n");
    try {
      const sootfit::FolderLock second(folder);
      ADD_FAILURE() << "a second lock was granted";
    } catch (const sootfit::InputError& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.rfind(folder + ": another sootfit run (pid " + std::to_string(::getpid()) + ")", 0), 0u)
          << message;
    }
  }
  EXPECT_NO_THROW(sootfit::FolderLock again(folder)) << "the lock goes with its holder";
}

}  // namespace
