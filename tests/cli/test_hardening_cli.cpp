// The command line under hostile or careless use (suite `HardeningCli`,
// issue 17): two runs into one folder, thread counts out of range, a signal
// at the very start, an interrupted re-run of a fit, and JSON nested 60 000
// levels deep (which crashed simulate and fit with SIGSEGV).
#include <chrono>
#include <csignal>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../support/scratch.hpp"
#include "../support/subprocess.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using sootfit::test::Child;
using sootfit::test::ChildOptions;
using sootfit::test::RunResult;
using sootfit::test::run_sootfit;
using sootfit::test::ScratchDir;
using sootfit::test::slurp;
using sootfit::test::write_text;

const std::string kSource = SOOTFIT_SOURCE_DIR;
const std::string kScene = kSource + "/data/scenes/single_particle_pull.json";
// The one-particle pull stretched to 1e9 steps: minutes of work.
const std::vector<std::string> kLongRun{"--set", "time.steps=1000000000", "--set", "output.sample_every_steps=1000"};

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// run_sootfit with its stdout.txt and stderr.txt in a new folder `log_dir`.
RunResult run_logged(const std::vector<std::string>& args, const fs::path& log_dir) {
  fs::create_directories(log_dir);
  return run_sootfit(args, log_dir);
}

std::vector<std::string> simulate_args(const fs::path& out, const std::vector<std::string>& extra = kLongRun) {
  std::vector<std::string> args{"simulate", kScene, "-q", "-o", out.string()};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

// The demo fit with a short converging BOBYQA stage (tolerance 1e-2, no
// covariance): complete in a few seconds, exit code 0.
fs::path write_converging_fit(const fs::path& dir) {
  json config = json::parse(slurp(kSource + "/fits/demo/fit.json"));
  config["scene"] = kScene;
  config["curves"][0]["file"] = kSource + "/data/curves/demo_single_particle_pull.csv";
  config["optimizer"] = {{"pipeline", json::array({{{"method", "LN_BOBYQA"}, {"max_evaluations", 200}, {"tolerance", 1e-2}}})},
                         {"covariance", false},
                         {"threads", 2}};
  const fs::path path = dir / "fit.json";
  write_text(path, config.dump(2));
  return path;
}

// A second simulate into the folder of a running one stops at once with exit
// code 2, naming the folder and the pid of the first (three runs with one -o
// used to interleave curve.csv).
TEST(HardeningCli, SecondRunIntoTheSameFolderExits2NamingTheHolder) {
  const ScratchDir dir("hardening_lock");
  const fs::path out = dir / "out";
  Child first(simulate_args(out), dir / "first.out", dir / "first.err");
  std::string pid;
  for (int k = 0; k < 600 && pid.empty(); ++k) {  // until the first run holds the folder (at most 60 s)
    pid = slurp(out / ".sootfit.lock");
    if (!pid.empty() && pid.back() == '\n') pid.pop_back();
    if (pid.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_FALSE(pid.empty()) << "the first run did not take the lock: " << slurp(dir / "first.err");
  ASSERT_TRUE(first.running());
  const RunResult second = run_logged(simulate_args(out, {}), dir / "second");
  EXPECT_EQ(second.exit_code, 2) << second.err;
  EXPECT_TRUE(contains(second.err, out.string())) << second.err;
  EXPECT_TRUE(contains(second.err, "another sootfit run (pid " + pid + ")")) << second.err;
  EXPECT_TRUE(first.running()) << "the second run must not disturb the first";
}

// -j takes what the configuration's optimizer.threads takes: 0 to 1024.
TEST(HardeningCli, ThreadCountOutOfRangeIsRefused) {
  const ScratchDir dir("hardening_threads");
  const std::string config = write_converging_fit(dir.path()).string();
  for (const std::string j : {"-1", "1000000", "two"}) {
    const RunResult r = run_logged({"fit", config, "-q", "--threads=" + j}, dir / ("j" + j));
    EXPECT_EQ(r.exit_code, 2) << j << ": " << r.err;
    EXPECT_TRUE(contains(r.err, "expected a number of threads from 0 (all cores) to 1024")) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "report.json")) << "nothing ran";
}

// A SIGINT that comes before the program is under way (here: sent at once,
// held pending until main has installed its handlers) ends the run like any
// other interruption: exit code 130 and outputs marked incomplete, not a death
// by the signal.
TEST(HardeningCli, SignalAtTheVeryStartExits130) {
  const ScratchDir dir("hardening_early_signal");
  const fs::path out = dir / "out";
  ChildOptions options;
  options.stop_signals_blocked = true;
  Child child(simulate_args(out), dir / "stdout.txt", dir / "stderr.txt", options);
  child.send(SIGINT);
  const auto ended = child.wait_for(std::chrono::seconds(60));
  ASSERT_TRUE(ended) << "still running 60 s after SIGINT";
  EXPECT_EQ(ended->signal, 0) << "killed by the signal";
  EXPECT_EQ(ended->exit_code, 130) << slurp(dir / "stderr.txt");
  EXPECT_EQ(json::parse(slurp(out / "summary.json")).at("complete"), false);
}

// A re-run of a fit interrupted at once replaces the complete report with an
// incomplete one; the complete set is kept, whole, in report.previous/, and
// no plot of the earlier run stays beside the new report.
TEST(HardeningCli, InterruptedRerunKeepsTheCompleteReport) {
  const ScratchDir dir("hardening_rerun");
  const std::string config = write_converging_fit(dir.path()).string();
  const RunResult complete = run_logged({"fit", config, "-q"}, dir / "first");
  ASSERT_EQ(complete.exit_code, 0) << complete.err;
  const std::string complete_json = slurp(dir / "report.json");

  ChildOptions options;
  options.stop_signals_blocked = true;
  Child rerun({"fit", config, "-q"}, dir / "rerun.out", dir / "rerun.err", options);
  rerun.send(SIGINT);
  const auto ended = rerun.wait_for(std::chrono::seconds(60));
  ASSERT_TRUE(ended);
  EXPECT_EQ(ended->exit_code, 130) << slurp(dir / "rerun.err");
  EXPECT_EQ(json::parse(slurp(dir / "report.json"))["statistics"]["complete"], false);
  EXPECT_FALSE(fs::exists(dir / "fit.png")) << "the earlier run's plot beside the incomplete report";
  EXPECT_EQ(slurp(dir / "report.previous" / "report.json"), complete_json);
  EXPECT_TRUE(fs::exists(dir / "report.previous" / "report.md"));
  EXPECT_TRUE(fs::exists(dir / "report.previous" / "report.h5"));
}

// JSON nested 60 000 levels deep where a number belongs: exit code 2 and a
// short message, for simulate and for fit (the scene and the configuration).
TEST(HardeningCli, DeepNestingExits2WithAShortMessage) {
  const ScratchDir dir("hardening_deep");
  const std::string deep = std::string(60000, '[') + std::string(60000, ']');
  std::string scene = slurp(kScene);
  const std::string key = "\"density_kg_m3\": 1700";
  ASSERT_TRUE(contains(scene, key));
  scene.replace(scene.find(key), key.size(), "\"density_kg_m3\": " + deep);
  write_text(dir / "deep_scene.json", scene);
  RunResult r = run_logged({"simulate", (dir / "deep_scene.json").string(), "-q", "-o", (dir / "out").string()}, dir / "simulate");
  EXPECT_EQ(r.exit_code, 2) << r.err.substr(0, 500);
  EXPECT_TRUE(contains(r.err, "nested more than 256 levels deep")) << r.err.substr(0, 500);
  EXPECT_LT(r.err.size(), 1000u);

  json config = json::parse(slurp(write_converging_fit(dir.path())));
  std::string text = config.dump(2);
  const std::string noise = "\"noise_N\": 1e-11";
  ASSERT_TRUE(contains(text, noise)) << text;
  text.replace(text.find(noise), noise.size(), "\"noise_N\": " + deep);
  write_text(dir / "deep_fit.json", text);
  r = run_logged({"fit", (dir / "deep_fit.json").string(), "-q", "-o", (dir / "report").string()}, dir / "fit");
  EXPECT_EQ(r.exit_code, 2) << r.err.substr(0, 500);
  EXPECT_TRUE(contains(r.err, "nested more than 256 levels deep")) << r.err.substr(0, 500);
  EXPECT_LT(r.err.size(), 1000u);
}

}  // namespace
