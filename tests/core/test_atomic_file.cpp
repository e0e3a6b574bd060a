// write_file_atomic when the write cannot succeed (suite `AtomicFile`): a
// folder that is a regular file or does not exist, a writer that throws, a
// file-size limit (RLIMIT_FSIZE in a death-test child: writes past it fail
// with EFBIG, as on a full disk) and a real full disk (a 64 KiB tmpfs, where
// mounting is permitted). Each time: one error line naming the path, the
// earlier file byte-identical, no temporary file left.
#include <sys/resource.h>

#include <csignal>
#include <cstdlib>
#include <iostream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "../support/scratch.hpp"
#include "sootfit/core/atomic_file.hpp"

namespace {

namespace fs = std::filesystem;
using sootfit::write_file_atomic;
using sootfit::test::file_names;
using sootfit::test::ScratchDir;
using sootfit::test::slurp;
using sootfit::test::TinyTmpfs;
using sootfit::test::write_text;

const std::string kEarlier = "{\"earlier\": \"good\"}\n";
const std::string kLarge(1 << 20, 'x');

// The message of the std::runtime_error that write_file_atomic(path, content) throws.
std::string failure(const fs::path& path, const std::string& content) {
  try {
    write_file_atomic(path.string(), content);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  ADD_FAILURE() << "writing " << path << " did not fail";
  return "";
}

// In a death-test child: writes 1 MiB to path under a 64 KiB file-size limit,
// prints the error and exits with 1 (0 if the write succeeded).
[[noreturn]] void write_under_file_size_limit(const fs::path& path) {
  std::signal(SIGXFSZ, SIG_IGN);
  const rlimit limit{64 << 10, 64 << 10};
  if (setrlimit(RLIMIT_FSIZE, &limit) != 0) std::_Exit(9);
  try {
    write_file_atomic(path.string(), kLarge);
  } catch (const std::runtime_error& e) {
    std::cerr << e.what() << std::endl;
    std::_Exit(1);
  }
  std::_Exit(0);
}

void expect_one_line_naming(const std::string& message, const fs::path& path) {
  EXPECT_NE(message.find(path.string()), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

TEST(AtomicFile, FolderThatIsARegularFileIsNamed) {
  const ScratchDir dir("atomic_file");
  write_text(dir / "plain", "not a folder\n");
  const fs::path target = dir / "plain" / "out.json";
  const std::string message = failure(target, kEarlier);
  expect_one_line_naming(message, target);
  EXPECT_NE(message.find("Not a directory"), std::string::npos) << message;
  EXPECT_EQ(file_names(dir.path()), std::set<std::string>{"plain"});
}

TEST(AtomicFile, MissingFolderIsNamed) {
  const ScratchDir dir("atomic_file");
  const fs::path target = dir / "missing" / "out.json";
  const std::string message = failure(target, kEarlier);
  expect_one_line_naming(message, target);
  EXPECT_NE(message.find("No such file or directory"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(dir / "missing"));
}

TEST(AtomicFile, WriterThatThrowsLeavesTheEarlierFileAndNoTemporary) {
  const ScratchDir dir("atomic_file");
  const fs::path target = dir / "out.json";
  write_text(target, kEarlier);
  EXPECT_THROW(write_file_atomic(target.string(),
                                 [](std::ostream& out) {
                                   out << "half of it";
                                   throw std::logic_error("writer failed");
                                 }),
               std::logic_error);
  EXPECT_EQ(slurp(target), kEarlier);
  EXPECT_EQ(file_names(dir.path()), std::set<std::string>{"out.json"});
}

TEST(AtomicFile, WriteBeyondTheFileSizeLimitLeavesTheEarlierFile) {
  const ScratchDir dir("atomic_file");
  const fs::path target = dir / "out.json";
  write_text(target, kEarlier);
  EXPECT_EXIT(write_under_file_size_limit(target), ::testing::ExitedWithCode(1),
              "cannot write .*out\\.json: File too large");
  EXPECT_EQ(slurp(target), kEarlier);
  EXPECT_EQ(file_names(dir.path()), std::set<std::string>{"out.json"});
}

TEST(AtomicFile, FullDiskLeavesTheEarlierFile) {
  const ScratchDir dir("atomic_file");
  const TinyTmpfs disk(dir / "disk", 64 << 10);
  if (!disk.mounted()) GTEST_SKIP() << disk.why();
  const fs::path target = disk.path() / "out.json";
  write_file_atomic(target.string(), kEarlier);
  const std::string message = failure(target, kLarge);
  expect_one_line_naming(message, target);
  EXPECT_NE(message.find("No space left on device"), std::string::npos) << message;
  EXPECT_EQ(slurp(target), kEarlier);
  EXPECT_EQ(file_names(disk.path()), std::set<std::string>{"out.json"});
}

}  // namespace
