// The shipped aggregate family (data/aggregates) is reproducible: the
// commands of data/aggregates/README.md, run with the built executable
// (SOOTFIT_EXE) from the repository root into a scratch folder, give the same
// bytes as the shipped files. The four free aggregates take a fraction of a
// second; the N = 50 deposition is 4e6 steps (about 12 s of one core).
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../support/scratch.hpp"
#include "../support/subprocess.hpp"

namespace {

namespace fs = std::filesystem;
using sootfit::test::RunResult;
using sootfit::test::slurp;

const fs::path kRoot = SOOTFIT_SOURCE_DIR;

class ShippedAggregates : public ::testing::Test {
 protected:
  // Runs `sootfit ARGS` in the repository root, as the README does.
  RunResult run(const std::vector<std::string>& args) const {
    return sootfit::test::run_sootfit(args, dir_, {.working_dir = kRoot});
  }

  // Expects the scratch file `name` to have the bytes of data/aggregates/`name`.
  void expect_same_bytes(const std::string& name) const {
    const std::string shipped = slurp(kRoot / "data/aggregates" / name);
    ASSERT_FALSE(shipped.empty()) << name;
    EXPECT_TRUE(slurp(dir_ / name) == shipped) << name << " differs from the shipped file";
  }

  const sootfit::test::ScratchDir scratch_{"shipped"};
  const fs::path& dir_ = scratch_.path();
};

TEST_F(ShippedAggregates, FreeAggregatesRegenerateBytewise) {
  for (const char* n : {"50", "150", "300", "1000"}) {
    const std::string name = std::string("fractal_N") + n + "_seed1.txt";
    SCOPED_TRACE(name);
    const RunResult r =
        run({"aggregate", "-n", n, "--df", "1.8", "--kf", "1.3", "--seed", "1", "-o", (dir_ / name).string()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    expect_same_bytes(name);
  }
}

TEST_F(ShippedAggregates, DepositionN50RegeneratesBytewise) {
  // Expected: the same deposited VTK and neck list, and the same summary
  // except for the wall time and the output paths.
  const std::string stem = "fractal_N50_seed1_deposited";
  const RunResult r = run({"deposit", "data/scenes/bench_deposition_N150.json", "--aggregate",
                           "data/aggregates/fractal_N50_seed1.txt", "--rotation-seed", "1", "-q", "-o",
                           (dir_ / (stem + ".vtk")).string(), "--necks-out", (dir_ / (stem + "_necks.csv")).string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_same_bytes(stem + ".vtk");
  expect_same_bytes(stem + "_necks.csv");
  nlohmann::json made = nlohmann::json::parse(slurp(dir_ / (stem + ".summary.json")));
  nlohmann::json shipped = nlohmann::json::parse(slurp(kRoot / "data/aggregates" / (stem + ".summary.json")));
  for (nlohmann::json* s : {&made, &shipped})
    for (const char* key : {"wall_seconds", "output", "necks_out"}) s->erase(key);
  EXPECT_EQ(made, shipped);
  EXPECT_TRUE(made.at("came_to_rest").get<bool>());
}

}  // namespace
