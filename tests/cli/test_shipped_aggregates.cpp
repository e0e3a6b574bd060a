// The shipped aggregate family (data/aggregates) is reproducible: the
// commands of data/aggregates/README.md, run with the built executable
// (SOOTFIT_EXE) from the repository root into a scratch folder, give the same
// bytes as the shipped files. The four free aggregates take a fraction of a
// second; the N = 50 deposition is 4e6 steps (about 12 s of one core). The
// larger depositions take minutes to hours: for them the test checks what the
// files claim (at rest on the substrate, every neck kept, and still at rest
// when read into a scene and simulated further).
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../support/scratch.hpp"
#include "../support/subprocess.hpp"
#include "sootfit/dem/simulation.hpp"
#include "sootfit/io/scene_reader.hpp"

namespace {

namespace fs = std::filesystem;
using sootfit::test::RunResult;
using sootfit::test::slurp;
using NeckSet = std::set<std::pair<int, int>>;

const fs::path kRoot = SOOTFIT_SOURCE_DIR;

// The `particle_i,particle_j` rows of a neck CSV.
NeckSet read_neck_csv(const fs::path& file) {
  std::ifstream in(file);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "particle_i,particle_j") << file;
  NeckSet necks;
  int i = 0, j = 0;
  char comma = 0;
  while (in >> i >> comma >> j) necks.insert({i, j});
  return necks;
}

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
    // The summary too, but for the output path.
    const std::string summary = std::string("fractal_N") + n + "_seed1.summary.json";
    nlohmann::json made = nlohmann::json::parse(slurp(dir_ / summary));
    nlohmann::json shipped = nlohmann::json::parse(slurp(kRoot / "data/aggregates" / summary));
    for (nlohmann::json* s : {&made, &shipped}) s->erase("output");
    EXPECT_EQ(made, shipped) << summary;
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

// The largest displacement of a particle of the scene's aggregate over
// `steps` steps started from the scene.
double largest_move(const sootfit::afm::Scene& scene, std::uint64_t steps) {
  sootfit::dem::Simulation sim(scene.dem);
  sim.run(steps);
  double moved = 0.0;
  for (std::size_t i = 0; i < scene.dem.positions_m.size(); ++i)
    moved = std::max(moved, (sim.state().x[i] - scene.dem.positions_m[i]).norm());
  return moved;
}

// Each shipped deposited aggregate, read into bench_deposition_N150.json the
// way data/aggregates/README.md says (the reader builds the necks again,
// fresh springs), rests, without air drag (in which N = 1000 was deposited)
// as well: a scene that uses it need not have air: lowest centres at z = R within 1 pm (the contact overlap
// under the Hamaker load is 2-4e-14 m), the summary's count of spheres touching, the
// reader's necks are exactly the N - 1 necks of `_necks.csv` (a spanning tree,
// none broken), the summary says it came to rest, and 1e5 more steps (5 ns)
// move no particle by more than 0.01 nm, the rest criterion's displacement.
TEST_F(ShippedAggregates, DepositedAggregatesRestKeepTheirNecksAndStayPut) {
  for (const int n : {50, 150, 300, 1000}) {
    const std::string stem = "fractal_N" + std::to_string(n) + "_seed1_deposited";
    SCOPED_TRACE(stem);
    const fs::path folder = kRoot / "data/aggregates";
    ASSERT_TRUE(fs::exists(folder / (stem + ".summary.json"))) << "not shipped";
    const nlohmann::json summary = nlohmann::json::parse(slurp(folder / (stem + ".summary.json")));
    EXPECT_TRUE(summary.at("came_to_rest").get<bool>());
    EXPECT_EQ(summary.at("necks_initial").get<int>(), n - 1);
    EXPECT_EQ(summary.at("necks_intact").get<int>(), n - 1);

    const sootfit::afm::Scene scene = sootfit::io::read_scene(
        (kRoot / "data/scenes/bench_deposition_N150.json").string(),
        {{"aggregate", nlohmann::json{{"file", (folder / (stem + ".vtk")).string()}}},
         {"initial_velocity_m_s", nlohmann::json::array({0.0, 0.0, 0.0})}});
    const double R = scene.dem.particles.radius_m;
    ASSERT_EQ(scene.dem.positions_m.size(), static_cast<std::size_t>(n));
    ASSERT_TRUE(scene.dem.necks.has_value());
    NeckSet from_reader;
    for (const sootfit::dem::Neck& neck : scene.dem.necks->necks)
      from_reader.insert({std::min(neck.i, neck.j), std::max(neck.i, neck.j)});
    EXPECT_EQ(from_reader, read_neck_csv(folder / (stem + "_necks.csv")));
    EXPECT_EQ(from_reader.size(), static_cast<std::size_t>(n - 1));

    double lowest = scene.dem.positions_m.front().z();
    int touching = 0;
    for (const sootfit::dem::Vec3& x : scene.dem.positions_m) {
      lowest = std::min(lowest, x.z());
      if (x.z() - R < 1e-10) ++touching;
    }
    EXPECT_NEAR(lowest, R, 1e-12);
    EXPECT_EQ(touching, summary.at("touching_substrate").get<int>());

    const double moved = largest_move(scene, 100000);
    std::printf("[ measured ] %s: largest move in 5 ns %.3g m\n", stem.c_str(), moved);
    EXPECT_LT(moved, 1e-11);
  }
}

// The check above can fail: the N = 50 aggregate lifted by 0.5 nm (inside
// the Hamaker range, off the contact) is pulled back. With the saturated
// sphere-plane force A R / (6 h0^2) = 2.3e-10 N on each of its 2 lowest
// spheres and a mass of 50 x 1.95e-20 kg, it accelerates at about 4.8e8 m/s^2
// and closes the gap in about 1.4 ns: within the 5 ns it moves by at least
// 0.5 nm, 50 times the bound. (What it cannot see is a slow rocking: a body
// started at rest that accelerates by less than about 1e6 m/s^2 stays within
// 0.01 nm over 5 ns. That is what deposit's rest criterion judges, over 10 ns
// windows with the velocities kept; `came_to_rest` above is its verdict.)
TEST_F(ShippedAggregates, StayPutCheckSeesAnAggregateOffTheSubstrate) {
  const fs::path file = kRoot / "data/aggregates/fractal_N50_seed1_deposited.vtk";
  const nlohmann::json summary =
      nlohmann::json::parse(slurp(kRoot / "data/aggregates/fractal_N50_seed1_deposited.summary.json"));
  const double lifted_z_m = summary.at("lowest_center_z_m").get<double>() + 0.5e-9;
  const sootfit::afm::Scene scene = sootfit::io::read_scene(
      (kRoot / "data/scenes/bench_deposition_N150.json").string(),
      {{"aggregate", nlohmann::json{{"file", file.string()}, {"lowest_center_z_m", lifted_z_m}}},
       {"initial_velocity_m_s", nlohmann::json::array({0.0, 0.0, 0.0})}});
  EXPECT_GT(largest_move(scene, 100000), 5e-10);
}

}  // namespace
