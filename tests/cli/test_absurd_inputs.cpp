// Inputs that would need absurd resources are refused up front (suite
// `AbsurdInputs`): a scene whose aggregate file would hold ~1e9 particles, runs
// of 1e14 and 1e15 steps, a curve of 1e12 rows, `aggregate -n 1e9` and
// `deposit -n 1e9`, a 10 GiB measured curve. The huge files are sparse (no
// disk used) and removed with the scratch folder. Each time: exit code 2 and
// one error line naming the file and key, with the estimate and the limit,
// within seconds and without a large allocation (peak memory under 200 MB).
#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../support/quick_fit.hpp"
#include "../support/scratch.hpp"
#include "../support/subprocess.hpp"

namespace {

namespace fs = std::filesystem;
using sootfit::test::ChildOptions;
using sootfit::test::RunResult;
using sootfit::test::run_sootfit;
using sootfit::test::ScratchDir;

const std::string kSource = SOOTFIT_SOURCE_DIR;
const std::string kScene = kSource + "/data/scenes/single_particle_pull.json";
constexpr long kMaxRssKb = 200 * 1000;
constexpr double kMaxSeconds = 10.0;
// Should a refusal fail, the run stops at 2 GB instead of filling the machine.
const ChildOptions kSafetyNet{std::nullopt, std::uintmax_t{2} << 30};

void expect_refused(const RunResult& r, const std::vector<std::string>& parts) {
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  for (const std::string& part : parts) EXPECT_NE(r.err.find(part), std::string::npos) << part << " not in: " << r.err;
  EXPECT_NE(r.err.find("resource_limits.hpp"), std::string::npos) << "says where the limits are: " << r.err;
  EXPECT_LT(r.max_rss_kb, kMaxRssKb) << "refused only after a large allocation";
  EXPECT_LT(r.wall_seconds, kMaxSeconds);
}

RunResult simulate(const ScratchDir& dir, const std::vector<std::string>& sets) {
  std::vector<std::string> args{"simulate", kScene, "-q", "-o", (dir / "out").string()};
  for (const std::string& s : sets) args.insert(args.end(), {"--set", s});
  return run_sootfit(args, dir.path(), kSafetyNet);
}

// 64 GB at ~60 bytes a line: about 1.07e9 particles, 1.07 TB to simulate.
TEST(AbsurdInputs, SceneWithABillionParticlesIsRefused) {
  const ScratchDir dir("absurd_inputs");
  const fs::path huge = dir / "huge.xyz";
  if (!sootfit::test::make_sparse_file(huge, 64'000'000'000)) GTEST_SKIP() << "no sparse files here";
  const RunResult r = simulate(dir, {"aggregate.file=" + huge.string()});
  expect_refused(r, {kScene, "key 'aggregate.file'", huge.string(), "64 GB", "1.07e+09 particles", "1.07 TB of memory",
                     "an aggregate file of at most 1.07 GB"});
  EXPECT_FALSE(fs::exists(dir / "out" / "summary.json"));
}

// One particle: 2e7 steps a second.
TEST(AbsurdInputs, RunOf1e15StepsIsRefusedWithItsWallTime) {
  const ScratchDir dir("absurd_inputs");
  expect_refused(simulate(dir, {"time.steps=1000000000000000"}),
                 {kScene, "key 'time.steps'", "579 days of one core", "1 particle x 1e+15 steps", "at most 30 days"});
}

// Below the old limit of 1e15 steps, still 58 days.
TEST(AbsurdInputs, RunOf1e14StepsIsRefusedToo) {
  const ScratchDir dir("absurd_inputs");
  expect_refused(simulate(dir, {"time.steps=100000000000000"}), {"key 'time.steps'", "57.9 days", "at most 30 days"});
}

// A duration of 100 s at the automatic step (about 1.6e-13 s) is 6.3e14 steps, a year.
TEST(AbsurdInputs, LongDurationIsRefusedNamingIt) {
  const ScratchDir dir("absurd_inputs");
  expect_refused(simulate(dir, {"time.duration_s=100"}), {"key 'time.duration_s'", "365 days of one core", "at most 30 days"});
}

// 1e12 steps would take 14 hours, but a row every step is 40 TB of curve.
TEST(AbsurdInputs, CurveBeyondTheMachinesMemoryIsRefused) {
  const ScratchDir dir("absurd_inputs");
  expect_refused(simulate(dir, {"time.steps=1000000000000", "output.sample_every_steps=1"}),
                 {"key 'output.sample_every_steps'", "40 TB of memory", "1e+12 curve rows", "this machine's memory"});
}

TEST(AbsurdInputs, GeneratingABillionParticlesIsRefused) {
  const ScratchDir dir("absurd_inputs");
  const fs::path out = dir / "a.xyz";
  const std::string estimate = "generating 1e+09 particles would take about 317 years";
  expect_refused(run_sootfit({"aggregate", "-n", "1000000000", "-o", out.string()}, dir.path(), kSafetyNet),
                 {"command line: -n", estimate, "512 GB of memory", "at most 30 days"});
  expect_refused(run_sootfit({"deposit", kScene, "-n", "1000000000", "-o", out.string()}, dir.path(), kSafetyNet),
                 {"command line: -n", estimate});
  EXPECT_FALSE(fs::exists(out));
}

// 10 GiB at ~30 bytes a line: 3.6e8 points, 54 GB to read.
TEST(AbsurdInputs, TenGigabyteCurveIsRefusedBeforeTheFit) {
  const ScratchDir dir("absurd_inputs");
  const fs::path huge = dir / "huge.csv";
  if (!sootfit::test::make_sparse_file(huge, std::uintmax_t{10} << 30)) GTEST_SKIP() << "no sparse files here";
  const fs::path config = sootfit::test::write_quick_fit(dir.path(), huge.string());
  const RunResult r = run_sootfit({"fit", config.string(), "-q", "-o", (dir / "report").string()}, dir.path(), kSafetyNet);
  expect_refused(r, {huge.string(), "10.7 GB", "3.58e+08 points", "53.7 GB of memory",
                     "a measured curve file of at most 1.07 GB"});
  EXPECT_FALSE(fs::exists(dir / "report" / "report.json"));
}

}  // namespace
