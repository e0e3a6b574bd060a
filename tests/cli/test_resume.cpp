// Resuming a killed fit from its evaluation cache (suite `Resume`): the demo
// fit (fits/demo/fit.json, about 200 forward runs of a few milliseconds) is
// killed with SIGKILL part-way, when some of its runs are in the cache, then
// run again with the same command: it must read those runs from the cache and
// reach a report.json identical to the uninterrupted fit's but for the timing
// and the count of cached runs. --no-cache writes no cache at all.
#include <csignal>
#include <chrono>
#include <filesystem>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../support/scratch.hpp"
#include "../support/subprocess.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using sootfit::test::Child;
using sootfit::test::ScratchDir;
using sootfit::test::slurp;

const std::string kDemo = std::string(SOOTFIT_SOURCE_DIR) + "/fits/demo/fit.json";

long cache_entries(const fs::path& dir) {
  long n = 0;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir / "cache", ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec))
    n += it->path().extension() == ".run";
  return n;
}

// The report without what may differ between two runs of the same fit.
json comparable(json report) {
  report["statistics"].erase("wall_seconds");
  report["statistics"].erase("n_cached_runs");
  return report;
}

TEST(Resume, AFitKilledPartWayResumesFromItsCacheToTheSameResult) {
  const ScratchDir dir("resume");
  fs::create_directories(dir / "reference_log");
  fs::create_directories(dir / "resumed_log");
  const auto reference = sootfit::test::run_sootfit({"fit", kDemo, "-o", (dir / "reference").string(), "-q", "--no-cache"},
                                                    dir / "reference_log");
  ASSERT_EQ(reference.exit_code, 0) << reference.err;
  EXPECT_FALSE(fs::exists(dir / "reference" / "cache")) << "--no-cache wrote a cache";

  const fs::path out = dir / "killed";
  long kept = 0;
  {
    Child fit({"fit", kDemo, "-o", out.string(), "-q"}, dir / "killed_out.txt", dir / "killed_err.txt");
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (cache_entries(out) < 60 && fit.running() && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ASSERT_TRUE(fit.running()) << "the fit ended before it could be killed";
    fit.send(SIGKILL);
    const auto exit = fit.wait_for(std::chrono::seconds(30));
    ASSERT_TRUE(exit.has_value());
    EXPECT_EQ(exit->signal, SIGKILL);
    kept = cache_entries(out);
  }
  ASSERT_GE(kept, 60);
  EXPECT_FALSE(fs::exists(out / "report.json")) << "the killed fit had finished";

  const auto resumed = sootfit::test::run_sootfit({"fit", kDemo, "-o", out.string(), "-q"}, dir / "resumed_log");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  const json first = json::parse(slurp(dir / "reference" / "report.json"));
  const json again = json::parse(slurp(out / "report.json"));
  EXPECT_GE(again["statistics"]["n_cached_runs"].get<long>(), kept);
  EXPECT_EQ(comparable(again), comparable(first));
  EXPECT_NE(slurp(out / "report.md").find("read from the evaluation cache"), std::string::npos);
}

}  // namespace
