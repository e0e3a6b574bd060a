// Deposition of a free aggregate onto the substrate (afm/deposition.hpp) and
// `sootfit deposit` end to end. The physics is that of the deposition
// benchmark scene (set A, all touching pairs necked, Hamaker, substrate); the
// aggregates are small generated ones (N = 20-24), so that the one run to rest
// (8.3e5 steps of 24 particles, 41 ns) takes a second or two. The CLI runs
// stop at a short time limit: determinism does not need a settled aggregate.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../support/scratch.hpp"
#include "../support/subprocess.hpp"
#include "sootfit/afm/deposition.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/dem/aggregate_generator.hpp"
#include "sootfit/io/aggregate_io.hpp"
#include "sootfit/io/scene_reader.hpp"

namespace {

namespace fs = std::filesystem;
using sootfit::dem::Vec3;
using sootfit::test::RunResult;
using sootfit::test::slurp;

const std::string kScene = std::string(SOOTFIT_SOURCE_DIR) + "/data/scenes/bench_deposition_N150.json";
constexpr double kR = 1.4e-8;  // the scene's particle radius

class Deposition : public ::testing::Test {
 protected:
  // Runs `sootfit deposit ARGS`.
  RunResult run_deposit(const std::vector<std::string>& args) const {
    std::vector<std::string> command{"deposit"};
    command.insert(command.end(), args.begin(), args.end());
    return sootfit::test::run_sootfit(command, dir_);
  }

  // The benchmark scene's physics with a generated aggregate, read the way
  // `sootfit deposit -n` reads it (so that the reader builds its necks).
  sootfit::afm::Scene scene_with_generated(int n, std::uint64_t seed) const {
    sootfit::dem::AggregateTarget target{n};
    target.radius_m = kR;
    target.seed = seed;
    const auto aggregate = sootfit::dem::generate_aggregate(target);
    const fs::path file = dir_ / "generated.xyz";
    sootfit::io::write_aggregate(file.string(), {aggregate.positions_m}, sootfit::io::AggregateFormat::Xyz, 1.0);
    return sootfit::io::read_scene(
        kScene, {{"aggregate.file", file.string()}, {"aggregate.format", "xyz"}, {"aggregate.length_unit_m", 1.0}});
  }

  const sootfit::test::ScratchDir scratch_{"deposition"};
  const fs::path& dir_ = scratch_.path();
};

double max_pair_distance_change(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = i + 1; j < a.size(); ++j)
      worst = std::max(worst, std::abs((a[i] - a[j]).norm() - (b[i] - b[j]).norm()));
  return worst;
}

TEST_F(Deposition, RotationsAndRigidPlacement) {
  const Eigen::Quaterniond q1 = sootfit::afm::random_rotation(7), q1b = sootfit::afm::random_rotation(7);
  const Eigen::Quaterniond q2 = sootfit::afm::random_rotation(8);
  EXPECT_NEAR(q1.norm(), 1.0, 1e-15);
  EXPECT_EQ(q1.coeffs(), q1b.coeffs());
  EXPECT_GT((q1.coeffs() - q2.coeffs()).norm(), 1e-3);
  EXPECT_TRUE(sootfit::afm::rotation_from_vector(Vec3::Zero()).coeffs() == Eigen::Quaterniond::Identity().coeffs());
  const Vec3 quarter(0.0, 0.0, std::acos(0.0));  // 90 degrees about z
  EXPECT_NEAR((sootfit::afm::rotation_from_vector(quarter) * Vec3::UnitX() - Vec3::UnitY()).norm(), 0.0, 1e-15);

  sootfit::dem::AggregateTarget target{20};
  target.radius_m = kR;
  const std::vector<Vec3> x = sootfit::dem::generate_aggregate(target).positions_m;
  const std::vector<Vec3> placed = sootfit::afm::place_rigidly(x, q1, 1.1 * kR);
  EXPECT_LT(max_pair_distance_change(x, placed), 1e-22);  // rigid: distances kept to rounding
  Vec3 mean = Vec3::Zero();
  double z_min = placed.front().z();
  for (const Vec3& p : placed) {
    mean += p;
    z_min = std::min(z_min, p.z());
  }
  mean /= static_cast<double>(placed.size());
  EXPECT_NEAR(mean.x(), 0.0, 1e-22);
  EXPECT_NEAR(mean.y(), 0.0, 1e-22);
  EXPECT_DOUBLE_EQ(z_min, 1.1 * kR);
}

// The main test: a small aggregate falls, lands and settles. Tolerances:
// the lowest centre sits at z = R within the contact overlap: the overlap
// under the Hamaker load is about F/k = 1e-10 N / 1e4 N/m = 1e-14 m, and 1 pm
// is allowed (the shipped depositions end 2-4e-14 m below R); no neck breaks
// (set A necks have no E_crit); and 1e5 further steps (5 ns) move no particle
// by more than 0.01 nm, the rest criterion's displacement.
TEST_F(Deposition, RestsOnTheSubstrateKeepsItsNecksAndStaysPut) {
  const sootfit::afm::Scene scene = scene_with_generated(24, 2);
  sootfit::afm::DepositionOptions options;  // defaults: 1 m/s, rotation seed 1
  const sootfit::afm::DepositionResult r = sootfit::afm::deposit(scene, options);

  ASSERT_TRUE(r.came_to_rest) << "after " << r.steps << " steps, kinetic energy per particle "
                              << r.final_ke_per_particle_J << " J";
  EXPECT_FALSE(r.interrupted);
  EXPECT_LT(r.final_ke_per_particle_J, options.ke_per_particle_J);
  // The start: a rigid motion of the scene's aggregate, lowest centre at 1.1 R.
  EXPECT_LT(max_pair_distance_change(scene.dem.positions_m, r.start_positions_m), 1e-22);
  double z0 = r.start_positions_m.front().z();
  for (const Vec3& p : r.start_positions_m) z0 = std::min(z0, p.z());
  EXPECT_NEAR(z0, 1.1 * kR, 1e-20);

  EXPECT_NEAR(r.resting.lowest_center_z_m, kR, 1e-12);
  EXPECT_GE(r.resting.touching, 1);
  for (const Vec3& p : r.positions_m) EXPECT_GT(p.z(), kR - 1e-12);
  EXPECT_EQ(r.initial_necks.size(), static_cast<std::size_t>(scene.neck_summary.kept));
  EXPECT_EQ(r.initial_necks.size(), 23u);  // a connected aggregate: a spanning tree
  EXPECT_EQ(r.intact_necks, r.initial_necks);

  const std::vector<Vec3> at_rest = r.simulation->state().x;
  r.simulation->run(100000);
  double moved = 0.0;
  for (std::size_t i = 0; i < at_rest.size(); ++i)
    moved = std::max(moved, (r.simulation->state().x[i] - at_rest[i]).norm());
  EXPECT_LT(moved, 1e-11);
}

TEST_F(Deposition, RejectsBadOptionsAndScenesWithoutSubstrate) {
  sootfit::afm::Scene scene = scene_with_generated(20, 1);
  sootfit::afm::DepositionOptions options;
  options.speed_m_s = -1.0;
  EXPECT_THROW(sootfit::afm::deposit(scene, options), sootfit::InputError);
  options.speed_m_s = 1.0;
  options.max_time_s = 0.0;
  EXPECT_THROW(sootfit::afm::deposit(scene, options), sootfit::InputError);
  options.max_time_s = 1e-9;
  scene.dem.substrate.reset();
  EXPECT_THROW(sootfit::afm::deposit(scene, options), sootfit::InputError);
}

TEST_F(Deposition, SameSeedSameBytes) {
  const auto deposit = [&](const std::string& name, const std::string& rotation_seed) {
    return run_deposit({kScene, "-q", "-n", "20", "--seed", "3", "--max-time-s", "3e-9", "-o",
                        (dir_ / (name + ".vtk")).string(), "--necks-out", (dir_ / (name + "_necks.csv")).string(),
                        "--rotation-seed", rotation_seed});
  };
  const RunResult a = deposit("a", "5");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const RunResult b = deposit("b", "5");
  ASSERT_EQ(b.exit_code, 0) << b.err;
  const RunResult c = deposit("c", "6");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_EQ(slurp(dir_ / "a.vtk"), slurp(dir_ / "b.vtk"));
  EXPECT_EQ(slurp(dir_ / "a_necks.csv"), slurp(dir_ / "b_necks.csv"));
  EXPECT_NE(slurp(dir_ / "a.vtk"), slurp(dir_ / "c.vtk"));
  EXPECT_NE(a.err.find("did not come to rest"), std::string::npos) << a.err;  // 3 ns is too short
  // ...and it was said up front: 200000 rest steps of 5e-14 s are 1e-8 s.
  EXPECT_NE(a.err.find("warning: deposit: --rest-steps 200000 steps of 5e-14 s last longer than --max-time-s 3e-09 s"),
            std::string::npos)
      << a.err;

  // The summary describes the file as it reads back.
  const nlohmann::json summary = nlohmann::json::parse(slurp(dir_ / "a.summary.json"));
  EXPECT_FALSE(summary["came_to_rest"].get<bool>());
  EXPECT_EQ(summary["steps"].get<int>(), 60000);
  EXPECT_EQ(summary["particles"].get<int>(), 20);
  EXPECT_EQ(summary["necks_initial"].get<int>(), 19);
  EXPECT_EQ(summary["necks_intact"].get<int>(), 19);
  const auto back = sootfit::io::read_aggregate((dir_ / "a.vtk").string(), sootfit::io::AggregateFormat::Vtk, kR);
  double z_min = back.positions_m.front().z(), z_max = z_min;
  for (const Vec3& p : back.positions_m) {
    z_min = std::min(z_min, p.z());
    z_max = std::max(z_max, p.z());
  }
  EXPECT_EQ(summary["lowest_center_z_m"].get<double>(), z_min);
  EXPECT_EQ(summary["highest_center_z_m"].get<double>(), z_max);
  const std::string necks = slurp(dir_ / "a_necks.csv");
  EXPECT_EQ(necks.substr(0, necks.find('\n')), "particle_i,particle_j");
  EXPECT_EQ(std::count(necks.begin(), necks.end(), '\n'), 20);  // header and 19 necks
}

TEST_F(Deposition, DepositsAGivenAggregateFile) {
  sootfit::dem::AggregateTarget target{20};
  target.radius_m = kR;
  target.seed = 4;
  const fs::path file = dir_ / "free.txt";
  sootfit::io::write_aggregate(file.string(), {sootfit::dem::generate_aggregate(target).positions_m},
                               sootfit::io::AggregateFormat::Mackowski, kR);
  const fs::path out = dir_ / "deposited.txt";
  const RunResult r = run_deposit(
      {kScene, "-q", "--aggregate", file.string(), "--rotation", "0,0,0", "--max-time-s", "1e-9", "-o", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json summary = nlohmann::json::parse(slurp(dir_ / "deposited.summary.json"));
  EXPECT_EQ(summary["aggregate"]["from"], "file");
  EXPECT_EQ(summary["necks_initial"].get<int>(), 19);
  const auto back = sootfit::io::read_aggregate(out.string(), sootfit::io::AggregateFormat::Mackowski, kR);
  EXPECT_EQ(back.positions_m.size(), 20u);
}

TEST_F(Deposition, BadInputExitsWithCode2) {
  // A scene without a substrate.
  nlohmann::json scene = nlohmann::json::parse(slurp(kScene));
  scene.erase("substrate");
  scene["hamaker"].erase("substrate");
  const fs::path no_substrate = dir_ / "no_substrate.json";
  std::ofstream(no_substrate) << scene.dump(2);
  const std::string out = (dir_ / "x.vtk").string();

  RunResult r = run_deposit({no_substrate.string(), "-q", "-n", "20", "-o", out});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("substrate"), std::string::npos) << r.err;
  r = run_deposit({kScene, "-q", "-n", "20", "--speed=-1", "-o", out});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--speed"), std::string::npos) << r.err;
  r = run_deposit({kScene, "-q", "-n", "20", "--speed", "-1", "-o", out});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = run_deposit({kScene, "-q", "-n", "20", "--aggregate", (dir_ / "x.txt").string(), "-o", out});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = run_deposit({kScene, "-q", "--aggregate", (dir_ / "missing.txt").string(), "-o", out});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = run_deposit({kScene, "-q", "-n", "20", "--rotation", "1,2", "-o", out});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = run_deposit({kScene, "-q", "-n", "20", "-o", (dir_ / "x.unknown").string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "x.vtk"));
}

// Refused before the run starts, each naming its option: an unwritable output
// (a folder under a file) for -o and for --necks-out, a negative value of an
// unsigned option (which would wrap round) and a generator target out of
// reach, two options naming one file (an output would replace the input
// aggregate, its summary, or another output), a time limit beyond the
// accepted run time and a start from rest out of the substrate's reach.
// Nothing is written.
TEST_F(Deposition, RefusesBeforeRunningWhatWouldFail) {
  sootfit::test::write_text(dir_ / "a_file", "not a folder\n");
  const std::string out = (dir_ / "x.vtk").string(), blocked = (dir_ / "a_file" / "y.csv").string();
  // A free aggregate as `sootfit aggregate` leaves it: the file and its summary.
  const std::string free_aggregate = (dir_ / "free.txt").string();
  ASSERT_EQ(sootfit::test::run_sootfit({"aggregate", "-n", "20", "-o", free_aggregate}, dir_).exit_code, 0);
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{kScene, "-q", "-n", "20", "-o", (dir_ / "a_file" / "x.vtk").string()}, "-o: cannot create the folder"},
      {{kScene, "-q", "-n", "20", "-o", out, "--necks-out", blocked}, "--necks-out: cannot create the folder"},
      {{kScene, "-q", "-n", "20", "--rotation-seed", "-3", "-o", out}, "--rotation-seed"},
      {{kScene, "-q", "-n", "20", "--seed", "-1", "-o", out}, "--seed"},
      {{kScene, "-q", "-n", "20", "--rest-steps", "-1", "-o", out}, "--rest-steps"},
      {{kScene, "-q", "-n", "100", "--df", "2.9", "-o", out}, "--df/--kf"},
      {{kScene, "-q", "-n", "20", "-o", out, "--necks-out", (dir_ / "x.summary.json").string()},
       "--necks-out: " + (dir_ / "x.summary.json").string() + " is also the file of -o (its summary)"},
      {{kScene, "-q", "-n", "20", "-o", out, "--necks-out", (dir_ / "sub" / ".." / "x.vtk").string()},
       "is also the file of -o"},
      {{kScene, "-q", "--aggregate", (dir_ / "x.vtk").string(), "-o", out}, "-o: " + out + " is also the file of --aggregate"},
      {{kScene, "-q", "--aggregate", free_aggregate, "-o", (dir_ / "free.vtk").string()},
       "-o (its summary): " + (dir_ / "free.summary.json").string() + " is also the file of --aggregate (its summary)"},
      // 1e6 s in steps of 5e-14 s: 2e19 steps, more than 64 bits count, and
      // far beyond the accepted run time.
      {{kScene, "-q", "-n", "20", "--max-time-s", "1e6", "-o", out}, "--max-time-s: at most 1e+06 s in steps of 5e-14 s"},
      // Starting at rest 28 nm up, beyond the 14 nm reach of the Hamaker
      // attraction, with no gravity: it could never land.
      {{kScene, "-q", "-n", "20", "--speed", "0", "--start-gap", "2", "-o", out}, "--speed: with --speed 0"},
  };
  for (const auto& [args, mention] : cases) {
    const RunResult r = run_deposit(args);
    EXPECT_EQ(r.exit_code, 2) << args.back() << "\n" << r.err;
    EXPECT_NE(r.err.find(mention), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(dir_ / "x.summary.json"));
  EXPECT_FALSE(fs::exists(dir_ / "free.vtk"));
}

// Three particles, two touching and one 2R away from them: the necks make
// two pieces, and deposit says so (and still runs).
TEST_F(Deposition, WarnsWhenTheNecksLeaveSeparatePieces) {
  sootfit::test::write_text(dir_ / "apart.xyz", "x,y,z\n0,0,0\n2,0,0\n6,0,0\n");
  const RunResult r = run_deposit({kScene, "-q", "--aggregate", (dir_ / "apart.xyz").string(), "--length-unit-m",
                                   "1.4e-8", "--max-time-s", "1e-11", "-o", (dir_ / "apart.vtk").string()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("hold the 3 particles in 2 separate pieces (2 necks would join them all)"), std::string::npos)
      << r.err;
}

// Necks that break are reported: with E_crit = 1e-22 J a set A neck
// (k = 1e5 N/m) breaks at a stretch of sqrt(2 E / k) = 0.045 pm, and the
// landing at 1 m/s strains the necks far more. The summary counts fewer
// intact necks than at the start, and `--necks-out` lists exactly the intact
// ones, each a pair still touching (centres 2R apart within d_crit = 1 nm).
TEST_F(Deposition, ReportsTheNecksThatBreak) {
  const fs::path out = dir_ / "weak.vtk", necks = dir_ / "weak_necks.csv";
  const RunResult r = run_deposit({kScene, "-q", "-n", "24", "--seed", "2", "--set", "necks.e_crit.value_J=1e-22",
                                   "--max-time-s", "2e-9", "-o", out.string(), "--necks-out", necks.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json summary = nlohmann::json::parse(slurp(dir_ / "weak.summary.json"));
  const int initial = summary.at("necks_initial").get<int>(), intact = summary.at("necks_intact").get<int>();
  EXPECT_EQ(initial, 23);
  EXPECT_LT(intact, initial);
  EXPECT_GT(intact, 0);
  const auto x = sootfit::io::read_aggregate(out.string(), sootfit::io::AggregateFormat::Vtk, kR).positions_m;
  std::istringstream rows(slurp(necks));
  std::string row;
  std::getline(rows, row);
  EXPECT_EQ(row, "particle_i,particle_j");
  int listed = 0;
  while (std::getline(rows, row)) {
    std::size_t i = 0, j = 0;
    ASSERT_EQ(std::sscanf(row.c_str(), "%zu,%zu", &i, &j), 2) << row;
    ASSERT_LT(i, x.size());
    ASSERT_LT(j, x.size());
    EXPECT_NEAR((x[i] - x[j]).norm(), 2.0 * kR, 1e-9) << row;
    ++listed;
  }
  EXPECT_EQ(listed, intact);
}

// A run stopped by the time limit says why it is not at rest. After 1e-11 s
// at 1 m/s the aggregate has fallen 0.01 nm of its 1.4 nm start gap: nothing
// touches yet. After 1e-9 s it has landed and still moves (the kinetic energy
// of 1 m/s alone is 1e-20 J a particle, far above the 1e-22 J threshold).
TEST_F(Deposition, SaysWhyItIsNotAtRest) {
  const std::string out = (dir_ / "short.vtk").string();
  RunResult r = run_deposit({kScene, "-q", "-n", "20", "--max-time-s", "1e-11", "-o", out});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("did not come to rest within 1e-11 s: no particle touches the substrate at the end"),
            std::string::npos)
      << r.err;
  r = run_deposit({kScene, "-q", "-n", "20", "--max-time-s", "1e-9", "-o", out});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("J at the end, above the threshold 1e-22 J"), std::string::npos) << r.err;
}

}  // namespace
