// The shipped aggregate family (data/aggregates) is reproducible: the
// commands of data/aggregates/README.md, run with the built executable
// (SOOTFIT_EXE) from the repository root into a scratch folder, give the same
// bytes as the shipped files. The four free aggregates take a fraction of a
// second; the N = 50 deposition is 4e6 steps (about 12 s of one core).
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;

const std::string kExe = SOOTFIT_EXE;
const fs::path kRoot = SOOTFIT_SOURCE_DIR;

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

class ShippedAggregates : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    dir_ = fs::path(::testing::TempDir()) / ("sootfit_shipped_" + std::to_string(::getpid()) + "_" + test);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }

  // Runs `sootfit ARGS` in the repository root, as the README does; returns the exit code.
  int run(const std::string& args) const {
    const std::string command = "cd " + quoted(kRoot.string()) + " && " + quoted(kExe) + " " + args + " >" +
                                quoted((dir_ / "stdout.txt").string()) + " 2>" + quoted((dir_ / "stderr.txt").string());
    const int status = std::system(command.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  // Expects the scratch file `name` to have the bytes of data/aggregates/`name`.
  void expect_same_bytes(const std::string& name) const {
    const std::string shipped = slurp(kRoot / "data/aggregates" / name);
    ASSERT_FALSE(shipped.empty()) << name;
    EXPECT_TRUE(slurp(dir_ / name) == shipped) << name << " differs from the shipped file";
  }

  fs::path dir_;
};

TEST_F(ShippedAggregates, FreeAggregatesRegenerateBytewise) {
  for (const char* n : {"50", "150", "300", "1000"}) {
    const std::string name = std::string("fractal_N") + n + "_seed1.txt";
    SCOPED_TRACE(name);
    ASSERT_EQ(run(std::string("aggregate -n ") + n + " --df 1.8 --kf 1.3 --seed 1 -o " + quoted((dir_ / name).string())), 0)
        << slurp(dir_ / "stderr.txt");
    expect_same_bytes(name);
  }
}

TEST_F(ShippedAggregates, DepositionN50RegeneratesBytewise) {
  // Expected: the same deposited VTK and neck list, and the same summary
  // except for the wall time and the output paths.
  const std::string stem = "fractal_N50_seed1_deposited";
  ASSERT_EQ(run("deposit data/scenes/bench_deposition_N150.json --aggregate data/aggregates/fractal_N50_seed1.txt "
                "--rotation-seed 1 -q -o " + quoted((dir_ / (stem + ".vtk")).string()) + " --necks-out " +
                quoted((dir_ / (stem + "_necks.csv")).string())),
            0)
      << slurp(dir_ / "stderr.txt");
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
