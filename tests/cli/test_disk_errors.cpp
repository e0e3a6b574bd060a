// `sootfit simulate`, `sootfit fit` and `sootfit aggregate` when their outputs cannot be written
// (suite `DiskErrors`). Each test first writes good outputs into a folder,
// then runs again into the same folder in a way that must fail: an output
// folder whose parent is a regular file, a file-size limit on the process
// (RLIMIT_FSIZE with SIGXFSZ ignored: a write past the limit fails with EFBIG,
// as on a full disk; permission bits would not stop root), or a real full
// disk (a tiny tmpfs, where mounting is permitted). Expected: a non-zero exit,
// one error line naming the file, every earlier file byte-identical and no
// temporary file left beside them.
#include <algorithm>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../support/quick_fit.hpp"
#include "../support/scratch.hpp"
#include "sootfit/core/folder_lock.hpp"
#include "../support/subprocess.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using sootfit::test::ChildOptions;
using sootfit::test::RunResult;
using sootfit::test::run_sootfit;
using sootfit::test::ScratchDir;
using sootfit::test::slurp;
using sootfit::test::TinyTmpfs;

const std::string kSource = SOOTFIT_SOURCE_DIR;
const std::string kScene = kSource + "/data/scenes/single_particle_pull.json";

using Snapshot = std::map<std::string, std::string>;  // file name -> content

// The outputs in a folder: all files but the folder lock, whose content is
// the pid of the last run.
Snapshot snapshot(const fs::path& dir) {
  Snapshot files;
  for (const std::string& name : sootfit::test::file_names(dir))
    if (name != sootfit::kFolderLockName) files[name] = slurp(dir / name);
  return files;
}

// The same file names with the same bytes (not printed: some are binary).
void expect_unchanged(const Snapshot& before, const fs::path& dir) {
  const Snapshot after = snapshot(dir);
  std::vector<std::string> names_before, names_after;
  for (const auto& [name, content] : before) names_before.push_back(name);
  for (const auto& [name, content] : after) names_after.push_back(name);
  ASSERT_EQ(names_after, names_before) << "files appeared or disappeared in " << dir;
  for (const auto& [name, content] : before) EXPECT_TRUE(after.at(name) == content) << name << " changed";
}

void expect_one_error_line_naming(const RunResult& r, const fs::path& file) {
  EXPECT_NE(r.exit_code, 0);
  EXPECT_GT(r.exit_code, 0) << "killed by a signal: " << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(file.string()), std::string::npos) << r.err;
}

RunResult simulate(const ScratchDir& dir, const fs::path& out, const std::vector<std::string>& sets,
                   const ChildOptions& options = {}) {
  std::vector<std::string> args{"simulate", kScene, "-q", "-o", out.string()};
  for (const std::string& s : sets) args.insert(args.end(), {"--set", s});
  return run_sootfit(args, dir.path(), options);
}

// A short run (165 curve rows, about 15 kB) and a long one (one row a step, about 15 MB).
const std::vector<std::string> kSmallCurve{"output.sample_every_steps=1000"};
const std::vector<std::string> kLargeCurve{"output.sample_every_steps=1"};

TEST(DiskErrors, SimulateIntoAFolderUnderARegularFileNamesIt) {
  const ScratchDir dir("disk_errors");
  sootfit::test::write_text(dir / "plain", "not a folder\n");
  const fs::path out = dir / "plain" / "out";
  const RunResult r = simulate(dir, out, kSmallCurve);
  expect_one_error_line_naming(r, out);
  EXPECT_NE(r.err.find("Not a directory"), std::string::npos) << r.err;
}

TEST(DiskErrors, SimulateBeyondTheFileSizeLimitKeepsTheEarlierOutputs) {
  const ScratchDir dir("disk_errors");
  const fs::path out = dir / "out";
  ASSERT_EQ(simulate(dir, out, kSmallCurve).exit_code, 0);
  const Snapshot before = snapshot(out);
  ASSERT_EQ(before.size(), 3u);  // curve.csv, events.csv, summary.json

  const RunResult r = simulate(dir, out, kLargeCurve, ChildOptions{1 << 20});
  expect_one_error_line_naming(r, out / "curve.csv");
  EXPECT_NE(r.err.find("File too large"), std::string::npos) << r.err;
  expect_unchanged(before, out);
}

// The trajectory (HDF5) fails while frames are appended or when it is closed.
TEST(DiskErrors, SimulateTrajectoryBeyondTheFileSizeLimitKeepsTheEarlierOne) {
  const ScratchDir dir("disk_errors");
  const fs::path out = dir / "out";
  ASSERT_EQ(simulate(dir, out, {"output.sample_every_steps=1000", "output.trajectory_every_steps=20000"}).exit_code, 0);
  const Snapshot before = snapshot(out);
  ASSERT_TRUE(before.count("trajectory.h5") && before.count("trajectory.xdmf"));

  const RunResult r =
      simulate(dir, out, {"output.sample_every_steps=1000", "output.trajectory_every_steps=2"}, ChildOptions{256 << 10});
  expect_one_error_line_naming(r, out / "trajectory.h5");
  expect_unchanged(before, out);
}

TEST(DiskErrors, SimulateOnAFullDiskKeepsTheEarlierOutputs) {
  const ScratchDir dir("disk_errors");
  const TinyTmpfs disk(dir / "disk", 128 << 10);
  if (!disk.mounted()) GTEST_SKIP() << disk.why();
  const fs::path out = disk.path() / "out";
  ASSERT_EQ(simulate(dir, out, kSmallCurve).exit_code, 0);
  const Snapshot before = snapshot(out);

  const RunResult r = simulate(dir, out, kLargeCurve);
  expect_one_error_line_naming(r, out / "curve.csv");
  EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
  expect_unchanged(before, out);
}

// The quick demo fit (tests/support/quick_fit.hpp): exit 4 once its report is written.
RunResult fit(const ScratchDir& dir, const fs::path& out, const ChildOptions& options = {}) {
  return run_sootfit({"fit", sootfit::test::write_quick_fit(dir.path()).string(), "-q", "-o", out.string()},
                     dir.path(), options);
}

TEST(DiskErrors, FitIntoAFolderUnderARegularFileNamesItBeforeFitting) {
  const ScratchDir dir("disk_errors");
  sootfit::test::write_text(dir / "plain", "not a folder\n");
  const fs::path out = dir / "plain" / "report";
  const RunResult r = fit(dir, out);
  expect_one_error_line_naming(r, out);
  EXPECT_EQ(r.out, "") << "the folder is checked before the fit runs";
}

// report.json (1.6 kB) is over a 1 kB limit: nothing is replaced.
TEST(DiskErrors, FitReportBeyondTheFileSizeLimitKeepsTheEarlierReport) {
  const ScratchDir dir("disk_errors");
  const fs::path out = dir / "report";
  ASSERT_EQ(fit(dir, out).exit_code, 4);
  const Snapshot before = snapshot(out);
  ASSERT_TRUE(before.count("report.json") && before.count("report.h5") && before.count("report.md"));

  const RunResult r = fit(dir, out, ChildOptions{1 << 10});
  expect_one_error_line_naming(r, out / "report.json");
  EXPECT_NE(r.err.find("File too large"), std::string::npos) << r.err;
  expect_unchanged(before, out);
}

// report.h5 (about 130 kB) is over a 16 kB limit: the report set is one, so
// no file of it is replaced (report.json used to be replaced by a new one
// beside the old report.h5).
TEST(DiskErrors, FitHdf5ReportBeyondTheFileSizeLimitKeepsTheEarlierSet) {
  const ScratchDir dir("disk_errors");
  const fs::path out = dir / "report";
  ASSERT_EQ(fit(dir, out).exit_code, 4);
  const Snapshot before = snapshot(out);

  const RunResult r = fit(dir, out, ChildOptions{16 << 10});
  expect_one_error_line_naming(r, out / "report.h5");
  expect_unchanged(before, out);
}

// 2000 particles are about 115 kB of xyz text, over a 64 kB limit.
TEST(DiskErrors, AggregateBeyondTheFileSizeLimitKeepsTheEarlierFile) {
  const ScratchDir dir("disk_errors");
  const fs::path out = dir / "aggregates";
  fs::create_directories(out);
  const fs::path file = out / "a.xyz";
  ASSERT_EQ(run_sootfit({"aggregate", "-n", "20", "-o", file.string()}, dir.path()).exit_code, 0);
  const Snapshot before = snapshot(out);

  const RunResult r = run_sootfit({"aggregate", "-n", "2000", "-o", file.string()}, dir.path(), ChildOptions{64 << 10});
  expect_one_error_line_naming(r, file);
  EXPECT_NE(r.err.find("File too large"), std::string::npos) << r.err;
  expect_unchanged(before, out);
}

}  // namespace
