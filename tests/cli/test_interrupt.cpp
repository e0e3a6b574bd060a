// SIGTERM and SIGINT during long runs of the built executable (suite
// `Interrupt`): `sootfit simulate` of the one-particle scene stretched to 1e9
// steps (minutes of work), and `sootfit recover` of the demo fit over 50 seeds
// (about 3 s a seed). Each must exit within 2 s of the signal with code 130,
// leaving outputs that parse and say that they are incomplete. (The fit is
// tested the same way in tests/fit/test_fitter.cpp.)
#include <chrono>
#include <csignal>
#include <filesystem>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../support/scratch.hpp"
#include "../support/subprocess.hpp"
#include "sootfit/io/measured_curve.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using sootfit::test::Child;
using sootfit::test::ChildExit;
using sootfit::test::ScratchDir;
using sootfit::test::slurp;

const std::string kSource = SOOTFIT_SOURCE_DIR;
constexpr auto kRunBeforeSignal = std::chrono::milliseconds(1200);
constexpr double kMaxSecondsToStop = 2.0;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// Lets the child run, sends the signal, and returns how it ended and how many
// seconds after the signal; fails the test if it had ended before the signal
// or does not end within 30 s of it.
std::pair<ChildExit, double> interrupt(Child& child, int signal, const fs::path& stderr_file) {
  std::this_thread::sleep_for(kRunBeforeSignal);
  EXPECT_TRUE(child.running()) << "the run ended before the signal: " << slurp(stderr_file);
  const auto sent = std::chrono::steady_clock::now();
  child.send(signal);
  const auto exit = child.wait_for(std::chrono::seconds(30));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count();
  EXPECT_TRUE(exit.has_value()) << "still running 30 s after signal " << signal;
  return {exit.value_or(ChildExit{}), seconds};
}

void expect_no_temporary_files(const fs::path& dir) {
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    EXPECT_NE(entry.path().extension(), ".tmp") << entry.path();
}

// simulate: the curve up to the last sample before the stop, a summary with
// "complete": false, the events file; for SIGTERM and for SIGINT.
TEST(Interrupt, SimulateStopsWithinTwoSecondsAndWritesAnIncompleteRun) {
  for (const int signal : {SIGTERM, SIGINT}) {
    SCOPED_TRACE(signal == SIGTERM ? "SIGTERM" : "SIGINT");
    const ScratchDir dir("interrupt_simulate_" + std::to_string(signal));
    const fs::path out = dir / "out";
    Child child({"simulate", kSource + "/data/scenes/single_particle_pull.json", "-q", "-o", out.string(), "--set",
                 "time.steps=1000000000", "--set", "output.sample_every_steps=1000"},
                dir / "stdout.txt", dir / "stderr.txt");
    const auto [ended, seconds] = interrupt(child, signal, dir / "stderr.txt");
    EXPECT_EQ(ended.exit_code, 130) << "signal " << ended.signal << "; " << slurp(dir / "stderr.txt");
    EXPECT_LT(seconds, kMaxSecondsToStop);
    EXPECT_TRUE(contains(slurp(dir / "stderr.txt"), "interrupted")) << slurp(dir / "stderr.txt");

    const json summary = json::parse(slurp(out / "summary.json"));  // throws (fails) if it is not JSON
    EXPECT_EQ(summary.at("complete"), false);
    const auto steps = summary.at("steps").get<std::uint64_t>();
    EXPECT_GT(steps, 1000u);
    EXPECT_LT(steps, summary.at("steps_planned").get<std::uint64_t>());

    // The project's own curve reader takes it: a header and rows up to the last sample.
    sootfit::io::CurveReadOptions columns;
    columns.axis_column = "time_s";
    columns.force_column = "force_apparent_N";
    const sootfit::io::MeasuredCurve curve = sootfit::io::read_measured_curve((out / "curve.csv").string(), columns);
    ASSERT_EQ(curve.segments.size(), 1u);
    EXPECT_EQ(curve.segments[0].axis.size(), steps / 1000 + 1);
    EXPECT_LE(curve.segments[0].axis.back(), summary.at("simulated_time_s").get<double>());
    EXPECT_EQ(slurp(out / "events.csv").substr(0, 7), "time_s,");
    expect_no_temporary_files(out);
  }
}

// recover: recovery.json and recovery.md of the seeds reached, marked incomplete.
TEST(Interrupt, RecoverStopsWithinTwoSecondsOnSigtermAndWritesAnIncompleteReport) {
  const ScratchDir dir("interrupt_recover");
  const fs::path out = dir / "out";
  Child child({"recover", kSource + "/fits/demo/fit.json", "--noise", "1e-11", "--seeds", "50", "-j", "1", "-q", "-o",
               out.string()},
              dir / "stdout.txt", dir / "stderr.txt");
  const auto [ended, seconds] = interrupt(child, SIGTERM, dir / "stderr.txt");
  EXPECT_EQ(ended.exit_code, 130) << "signal " << ended.signal << "; " << slurp(dir / "stderr.txt");
  EXPECT_LT(seconds, kMaxSecondsToStop);

  const json report = json::parse(slurp(out / "recovery.json"));  // throws (fails) if it is not JSON
  EXPECT_EQ(report.at("complete"), false);
  EXPECT_LT(report.at("seeds").get<int>(), 50);
  EXPECT_TRUE(report.at("parameters").contains("hamaker.tip.A_J")) << report.dump(2);
  EXPECT_TRUE(contains(slurp(out / "recovery.md"), "INCOMPLETE")) << slurp(out / "recovery.md");
  expect_no_temporary_files(out);
}

}  // namespace

// The quasi-static protocol behaves alike: the one-particle jump-to-contact
// scene with a step of 1 pm (30 000 equilibria of about 1 ms each, far longer
// than the wait) stops within 2 s with 130, its curve and summary marked incomplete.
TEST(Interrupt, QuasiStaticSimulateStopsAndWritesAnIncompleteRun) {
  const ScratchDir dir("interrupt_quasi_static");
  const fs::path out = dir / "out";
  Child child({"simulate", kSource + "/data/scenes/study_quasi_static/jump_to_contact.json", "-q", "-o", out.string(),
               "--set", "protocol.step_m=1e-12", "--set", "protocol.min_step_m=1e-12", "--set", "protocol.max_step_m=1e-12"},
              dir / "stdout.txt", dir / "stderr.txt");
  const auto [ended, seconds] = interrupt(child, SIGINT, dir / "stderr.txt");
  EXPECT_EQ(ended.exit_code, 130) << "signal " << ended.signal << "; " << slurp(dir / "stderr.txt");
  EXPECT_LT(seconds, kMaxSecondsToStop);
  const json summary = json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(summary.at("complete"), false);
  EXPECT_GT(summary.at("quasi_static").at("equilibria").get<int>(), 10);
  const std::string curve = slurp(out / "curve.csv");
  EXPECT_EQ(curve.rfind("base_z_m,tip_z_m,force_tip_N,force_apparent_N,relax_steps,relaxed,event\n", 0), 0u);
  EXPECT_EQ(curve.back(), '\n');
  expect_no_temporary_files(out);
}
