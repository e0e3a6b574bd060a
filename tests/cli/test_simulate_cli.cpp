// `sootfit simulate` end to end: help texts, exit codes, the output files and
// their headers, determinism, coupled mode and the trajectory output. Runs the
// built executable (SOOTFIT_EXE); every run here is the one-particle scene,
// well under a second each.
#include <algorithm>
#include <filesystem>
#include <fstream>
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

const std::string kScene = std::string(SOOTFIT_SOURCE_DIR) + "/data/scenes/single_particle_pull.json";

std::string first_line(const fs::path& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

class SimulateCli : public ::testing::Test {
 protected:
  RunResult run(const std::vector<std::string>& args) const { return sootfit::test::run_sootfit(args, dir_); }

  RunResult simulate(const std::string& out_name, const std::vector<std::string>& extra = {}) const {
    std::vector<std::string> args{"simulate", kScene, "-q", "-o", (dir_ / out_name).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return run(args);
  }

  const sootfit::test::ScratchDir scratch_{"simulate_cli"};
  const fs::path& dir_ = scratch_.path();
};

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST_F(SimulateCli, TopLevelHelp) {
  const RunResult r = run({"--help"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "simulate")) << r.out;
}

TEST_F(SimulateCli, SimulateHelpListsEveryOption) {
  const RunResult r = run({"simulate", "--help"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  for (const char* option : {"--out", "-o", "--set", "--quiet", "-q", "scene"}) {
    EXPECT_TRUE(contains(r.out, option)) << option << " missing from:\n" << r.out;
  }
  EXPECT_TRUE(contains(r.out, "curve.csv")) << r.out;
}

TEST_F(SimulateCli, CommandLineErrorsExitWithTwo) {
  EXPECT_EQ(run({}).exit_code, 2);                         // no subcommand
  EXPECT_EQ(run({"simulate"}).exit_code, 2);               // no scene
  EXPECT_EQ(run({"simulate", kScene, "--bogus"}).exit_code, 2);
  const RunResult bad_set = run({"simulate", kScene, "-q", "-o", (dir_ / "x").string(), "--set", "no_equals_sign"});
  EXPECT_EQ(bad_set.exit_code, 2) << bad_set.err;
  EXPECT_TRUE(contains(bad_set.err, "dotted.key=value")) << bad_set.err;
}

TEST_F(SimulateCli, BadSceneExitsWithTwoAndNamesFileAndKey) {
  nlohmann::json scene = nlohmann::json::parse(slurp(kScene));
  scene["protocol"]["approach_sped_m_s"] = 1.0;
  // The aggregate path is relative to the scene file: point it at the shipped one.
  scene["aggregate"]["file"] = (fs::path(SOOTFIT_SOURCE_DIR) / "data" / "aggregates" / "single_particle.xyz").string();
  const fs::path file = dir_ / "bad_scene.json";
  std::ofstream(file) << scene.dump(2) << "\n";
  const RunResult r = run({"simulate", file.string(), "-q", "-o", (dir_ / "out").string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, file.string())) << r.err;
  EXPECT_TRUE(contains(r.err, "protocol.approach_sped_m_s")) << r.err;
  EXPECT_TRUE(contains(r.err, "unknown key")) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "out" / "curve.csv"));
}

TEST_F(SimulateCli, OverrideTypoExitsWithTwo) {
  const RunResult r = simulate("out", {"--set", "contact.sliding.muu=0.5"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "contact.sliding.muu")) << r.err;
}

TEST_F(SimulateCli, SingleParticlePullWritesItsOutputs) {
  const RunResult r = simulate("out");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << "quiet run, no warnings expected: " << r.err;
  EXPECT_TRUE(contains(r.out, "outputs in")) << r.out;
  const fs::path out = dir_ / "out";
  EXPECT_EQ(first_line(out / "curve.csv"), "time_s,tip_z_m,force_tip_N,force_apparent_N");
  EXPECT_EQ(first_line(out / "events.csv"), "time_s,particle_i,particle_j,energy_J");
  EXPECT_FALSE(fs::exists(out / "trajectory.h5"));

  const nlohmann::json summary = nlohmann::json::parse(slurp(out / "summary.json"));
  for (const char* key : {"steps", "dt_s", "dt_choice", "particles", "necks", "wall_seconds",
                          "particle_steps_per_second", "interactions"}) {
    EXPECT_TRUE(summary.contains(key)) << key;
  }
  EXPECT_EQ(summary["particles"], 1);
  EXPECT_EQ(summary["complete"], true);
  EXPECT_EQ(summary["steps"], summary["steps_planned"]);
  EXPECT_GT(summary["dt_s"].get<double>(), 0.0);
  EXPECT_EQ(summary["dt_choice"]["automatic"], true);  // the scene says "auto"
  EXPECT_EQ(summary["necks"]["kept"], 0);
  EXPECT_EQ(summary["probe_particle"], 0);

  // The curve: one row per 100 steps plus the last, starting 2 nm above the particle top.
  std::ifstream curve(out / "curve.csv");
  std::string line;
  std::getline(curve, line);
  std::getline(curve, line);
  EXPECT_EQ(line.substr(0, 2), "0,");
  std::size_t rows = 1;
  while (std::getline(curve, line)) ++rows;
  const auto steps = summary["steps"].get<std::uint64_t>();
  EXPECT_EQ(rows, steps / 100 + 1 + (steps % 100 != 0 ? 1 : 0));
  // The particle is pulled off: the largest pull is a tenth of a nanonewton or more.
  EXPECT_GT(summary["max_pull_force_N"].get<double>(), 1e-10);
}

TEST_F(SimulateCli, SameSceneTwiceGivesTheSameCurve) {
  ASSERT_EQ(simulate("a").exit_code, 0);
  ASSERT_EQ(simulate("b").exit_code, 0);
  const std::string a = slurp(dir_ / "a" / "curve.csv");
  EXPECT_GT(a.size(), 1000u);
  EXPECT_TRUE(a == slurp(dir_ / "b" / "curve.csv")) << "curve.csv differs between two identical runs";
  EXPECT_TRUE(slurp(dir_ / "a" / "events.csv") == slurp(dir_ / "b" / "events.csv"));
}

// A given dt of 1e-9 s, far above the stability limit (about 1e-13 s here):
// exit 3, and summary.json says what happened, with the message; the
// message suggests a step below the one that failed.
TEST_F(SimulateCli, AnUnstableRunWritesASummarySayingSo) {
  const RunResult r = simulate("unstable", {"--set", "time.dt_s=1e-9"});
  ASSERT_EQ(r.exit_code, 3) << r.err;
  const nlohmann::json summary = nlohmann::json::parse(slurp(dir_ / "unstable" / "summary.json"));
  EXPECT_EQ(summary["unstable"], true);
  EXPECT_EQ(summary["complete"], false);
  EXPECT_TRUE(contains(summary["error"].get<std::string>(), "stability limit")) << summary.dump();
  const std::size_t at = r.err.find("dt <= ");
  ASSERT_NE(at, std::string::npos) << r.err;
  EXPECT_LT(std::stod(r.err.substr(at + 6)), 1e-9) << r.err;
}

TEST_F(SimulateCli, CoupledModeAddsTheBaseColumn) {
  const RunResult r = simulate("coupled", {"--set", "cantilever.mode=coupled", "--set", "cantilever.k_c_N_m=0.005"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(first_line(dir_ / "coupled" / "curve.csv"), "time_s,tip_z_m,force_tip_N,force_apparent_N,base_z_m");
  const nlohmann::json summary = nlohmann::json::parse(slurp(dir_ / "coupled" / "summary.json"));
  EXPECT_EQ(summary["cantilever_mode"], "coupled");
  // Every row has five fields.
  std::ifstream curve(dir_ / "coupled" / "curve.csv");
  std::string line;
  std::getline(curve, line);
  int rows = 0;
  while (std::getline(curve, line)) {
    ++rows;
    ASSERT_EQ(std::count(line.begin(), line.end(), ','), 4) << line;
  }
  EXPECT_GT(rows, 100);
}

// The quasi-static protocol writes one curve row per equilibrium, one event
// row per snap (the jump to contact, the tip's release and its jump off) and
// the neck ruptures apart, with the columns data/scenes/README.md names.
TEST_F(SimulateCli, QuasiStaticWritesEquilibriaAndSnaps) {
  const std::string scene = std::string(SOOTFIT_SOURCE_DIR) + "/data/scenes/study_quasi_static/jump_to_contact.json";
  const RunResult r = run({"simulate", scene, "-q", "-o", (dir_ / "qs").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(first_line(dir_ / "qs" / "curve.csv"), "base_z_m,tip_z_m,force_tip_N,force_apparent_N,relax_steps,relaxed,event");
  EXPECT_EQ(first_line(dir_ / "qs" / "events.csv"),
            "event,kind,base_z_m,step_m,row_before,row_after,force_apparent_before_N,force_apparent_after_N,"
            "energy_released_J,necks_broken");
  EXPECT_EQ(first_line(dir_ / "qs" / "ruptures.csv"), "time_s,particle_i,particle_j,energy_J");
  const std::string events = slurp(dir_ / "qs" / "events.csv");
  EXPECT_TRUE(contains(events, ",tip_contact,")) << events;
  EXPECT_TRUE(contains(events, ",tip_jump_off,")) << events;
  const nlohmann::json summary = nlohmann::json::parse(slurp(dir_ / "qs" / "summary.json"));
  EXPECT_EQ(summary["protocol"], "quasi_static");
  EXPECT_EQ(summary["quasi_static"]["snaps"], 3);
  EXPECT_EQ(summary["quasi_static"]["unrelaxed_steps"], 0);
  EXPECT_TRUE(contains(r.out, "equilibria")) << r.out;
}

TEST_F(SimulateCli, TrajectoryRunWritesHdf5AndXdmf) {
  const RunResult r = simulate("traj", {"--set", "output.trajectory_every_steps=20000"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path out = dir_ / "traj";
  EXPECT_TRUE(fs::exists(out / "trajectory.h5"));
  EXPECT_TRUE(fs::exists(out / "trajectory.xdmf"));
  EXPECT_FALSE(fs::exists(out / "trajectory.h5.tmp"));
  EXPECT_GT(fs::file_size(out / "trajectory.h5"), 0u);
  EXPECT_TRUE(contains(slurp(out / "trajectory.xdmf"), "trajectory.h5"));
  // HDF5 signature.
  EXPECT_EQ(slurp(out / "trajectory.h5").substr(0, 4), "\x89HDF");
}

}  // namespace
