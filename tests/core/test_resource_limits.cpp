// The resource checks themselves (suite `ResourceLimits`): the boundaries of
// the limits, the wording of the estimates, and that ordinary inputs pass.
#include <string>

#include <gtest/gtest.h>

#include "../support/scratch.hpp"
#include "sootfit/core/resource_limits.hpp"

namespace {

namespace limits = sootfit::limits;

TEST(ResourceLimits, RunTimeLimitIsThirtyDaysAtTheStatedRate) {
  const double steps_in_30_days = limits::kMaxRunSeconds * limits::kParticleStepsPerSecond;
  EXPECT_FALSE(limits::run_time_problem(1.0, steps_in_30_days));
  EXPECT_FALSE(limits::run_time_problem(150.0, steps_in_30_days / 150.0));
  const auto problem = limits::run_time_problem(150.0, 1.01 * steps_in_30_days / 150.0);
  ASSERT_TRUE(problem);
  EXPECT_NE(problem->find("about 30.3 days"), std::string::npos) << *problem;
  EXPECT_NE(problem->find("150 particles x"), std::string::npos) << *problem;
}

// The published run (150 particles, 1.2e7 steps) and the largest benchmark pass.
TEST(ResourceLimits, ShippedRunsPass) {
  EXPECT_FALSE(limits::run_time_problem(150.0, 1.2e7));
  EXPECT_FALSE(limits::run_memory_problem(150.0, 1.2e7 / 100.0));
  EXPECT_FALSE(limits::run_time_problem(1000.0, 1e5));
  EXPECT_FALSE(limits::generator_problem(1e5));
}

TEST(ResourceLimits, MemoryLimitIsTheMachinesMemory) {
  const double ram = limits::memory_limit_bytes();
  EXPECT_GT(ram, 1e8);
  EXPECT_FALSE(limits::run_memory_problem(0.5 * ram / limits::kSimulationBytesPerParticle, 0.0));
  const auto problem = limits::run_memory_problem(2.0 * ram / limits::kSimulationBytesPerParticle, 0.0);
  ASSERT_TRUE(problem);
  EXPECT_NE(problem->find(limits::describe_bytes(ram)), std::string::npos) << *problem;
}

TEST(ResourceLimits, TextFileLimitIsOneGibibyte) {
  const sootfit::test::ScratchDir dir("resource_limits");
  const auto file = dir / "curve.csv";
  sootfit::test::write_text(file, "time_s,force_N\n0,0\n");
  EXPECT_FALSE(limits::text_file_problem(file.string(), limits::kMeasuredCurveFile));
  EXPECT_FALSE(limits::text_file_problem((dir / "missing.csv").string(), limits::kMeasuredCurveFile));
  EXPECT_FALSE(limits::text_file_problem(dir.path().string(), limits::kMeasuredCurveFile));  // a folder
  if (!sootfit::test::make_sparse_file(file, (std::uintmax_t{1} << 30) + 1)) GTEST_SKIP() << "no sparse files here";
  const auto problem = limits::text_file_problem(file.string(), limits::kMeasuredCurveFile);
  ASSERT_TRUE(problem);
  EXPECT_NE(problem->find("the file is 1.07 GB"), std::string::npos) << *problem;
}

TEST(ResourceLimits, Descriptions) {
  EXPECT_EQ(limits::describe_bytes(512), "512 bytes");
  EXPECT_EQ(limits::describe_bytes(1.5e9), "1.5 GB");
  EXPECT_EQ(limits::describe_seconds(90), "90 s");
  EXPECT_EQ(limits::describe_seconds(600), "10 minutes");
  EXPECT_EQ(limits::describe_seconds(5 * 3600), "5 hours");
  EXPECT_EQ(limits::describe_seconds(30 * 86400), "30 days");
  EXPECT_EQ(limits::describe_seconds(1e10), "317 years");
}

}  // namespace
