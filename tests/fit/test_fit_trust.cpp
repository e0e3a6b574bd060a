// What a fit says about its own trustworthiness (suite FitTrust): the
// goodness-of-fit p-value of a false minimum, the multistart stage that finds
// the better one, the covariance scaling and the profile-likelihood
// intervals, and the progress lines.
//
// Two synthetic curves, made in process at known values with seeded noise:
// - chain3: data/scenes/chain3_pull.json at its own E_crit = 3e-20 J, noise
//   1e-11 N (seed 7), 12851 points, about 0.3 s per forward run. Fitted for
//   E_crit alone from 2e-19 J, where the pull breaks a different set of necks:
//   chi-square is flat in E_crit there, so a local fit cannot leave.
// - single particle: data/scenes/single_particle_pull.json shortened as in
//   the Fitter suite, the two Hamaker constants, about 20 ms per run.
#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sootfit/afm/experiment.hpp"
#include "sootfit/fit/fit_config.hpp"
#include "sootfit/fit/fitter.hpp"
#include "sootfit/fit/goodness_of_fit.hpp"
#include "sootfit/fit/report.hpp"
#include "sootfit/io/scene_reader.hpp"
#include "../support/scratch.hpp"
#include "../support/subprocess.hpp"
#include "../support/synthetic_curve.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace sootfit;

const std::string kSource = SOOTFIT_SOURCE_DIR;
const std::string kChain3 = kSource + "/data/scenes/chain3_pull.json";
const std::string kSingle = kSource + "/data/scenes/single_particle_pull.json";
constexpr double kNoise = 1e-11;  // N

bool has_warning(const fit::FitResult& r, const std::string& part) {
  for (const std::string& w : r.warnings) {
    if (w.find(part) != std::string::npos) return true;
  }
  return false;
}

class FitTrust : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_.emplace("fit_trust");
    test::write_synthetic_curve({kChain3, {}, kNoise, 7}, scratch_->path() / "chain3.csv");
    test::write_synthetic_curve({kSingle,
                                 {{"protocol.final_height_m", 4.3e-8}, {"protocol.dwell_s", 1e-9},
                                  {"hamaker.substrate.A_J", 1e-19}, {"hamaker.tip.A_J", 1e-18}},
                                 kNoise, 3},
                                scratch_->path() / "single.csv");
  }
  static void TearDownTestSuite() { scratch_.reset(); }

  static json chain3_config(const json& pipeline) {
    return {{"scene", kChain3},
            {"curves", json::array({{{"file", "../chain3.csv"}, {"axis", "time"}, {"noise_N", kNoise}}})},
            {"residual", {{"kind", "pointwise"}}},
            {"parameters", {{"necks.e_crit.value_J", {{"initial", 2e-19}, {"lower", 3e-21}, {"upper", 3e-19}}}}},
            {"optimizer", {{"threads", 2}, {"pipeline", pipeline}}}};
  }
  static json single_config(const json& optimizer) {
    json o = optimizer;
    o["threads"] = 2;
    o["pipeline"] = json::array({{{"method", "ceres"}, {"max_iterations", 30}, {"relative_step", 0.001}}});
    return {{"scene", kSingle},
            {"scene_overrides", {{"protocol.final_height_m", 4.3e-8}, {"protocol.dwell_s", 1e-9}}},
            {"curves", json::array({{{"file", "../single.csv"}, {"axis", "time"}, {"noise_N", kNoise}}})},
            {"residual", {{"kind", "pointwise"}}},
            {"parameters",
             {{"hamaker.substrate.A_J", {{"initial", 2e-19}, {"lower", 1e-20}, {"upper", 2e-18}}},
              {"hamaker.tip.A_J", {{"initial", 5e-19}, {"lower", 2e-19}, {"upper", 2e-17}}}}},
            {"optimizer", o}};
  }

  static fit::FitResult fit(const std::string& name, const json& config, std::vector<std::string>* log = nullptr) {
    const fs::path folder = scratch_->path() / name;
    fs::create_directories(folder);
    test::write_text(folder / "fit.json", config.dump(2));
    fit::FitOptions options;
    if (log) options.log = [log](const std::string& line) { log->push_back(line); };
    return fit::run_fit(fit::read_fit_config((folder / "fit.json").string()), options);
  }

  static std::optional<test::ScratchDir> scratch_;
};

std::optional<test::ScratchDir> FitTrust::scratch_;

const json kCeres = {{"method", "ceres"}, {"max_iterations", 20}, {"max_evaluations", 60}, {"relative_step", 0.001}};

// The local fit stays where it started (chi-square about 2e5 for 12850
// points): the p-value underflows to about zero, far below 1e-3, and the
// report says so in its first lines.
TEST_F(FitTrust, AFalseMinimumIsReportedAsNotDescribingTheData) {
  const fit::FitResult r = fit("false_minimum", chain3_config(json::array({kCeres})));
  EXPECT_GT(r.statistics.chi_square, 5e4);
  EXPECT_LT(r.statistics.goodness_of_fit_p, fit::kGoodnessOfFitWarningP);
  EXPECT_TRUE(has_warning(r, "does not describe the data to within the noise"));
  const std::string md = fit::report_markdown(r, "", "");
  const std::size_t statistics = md.find("Fit Statistics");
  EXPECT_LT(md.find("The model does not describe the data to within the noise"), statistics);
  EXPECT_TRUE(report_json(r)["statistics"]["goodness_of_fit_p"].is_number());
}

// Four starts over [3e-21, 3e-19] J: at least one lands where the same necks
// break as in the data, with chi-square near its expectation (12850 +- 160),
// so p is no longer small; the list holds the distinct minima, best first,
// and the worse one reached from the configured start.
TEST_F(FitTrust, MultistartFindsTheBetterMinimumAndListsTheOthers) {
  json multistart = kCeres;
  multistart["method"] = "multistart";
  multistart["starts"] = 4;
  const fit::FitResult r = fit("multistart", chain3_config(json::array({multistart})));
  ASSERT_GE(r.minima.size(), 2u);
  for (std::size_t m = 1; m < r.minima.size(); ++m) EXPECT_LE(r.minima[0].chi_square, r.minima[m].chi_square);
  int starts = 0;
  for (const fit::Minimum& m : r.minima) starts += m.starts;
  EXPECT_EQ(starts, 4);
  EXPECT_DOUBLE_EQ(r.statistics.chi_square, r.minima.front().chi_square);
  EXPECT_LT(r.statistics.chi_square, 13500.0);
  EXPECT_GT(r.statistics.goodness_of_fit_p, fit::kGoodnessOfFitWarningP);
  EXPECT_EQ(report_json(r)["minima"].size(), r.minima.size());
  // convergence.png marks the stages and the reported point, which is the
  // evaluation whose chi-square the report gives.
  ASSERT_GE(r.stages.size(), 2u);
  EXPECT_EQ(r.stages[0].name, "multistart (ceres)");
  EXPECT_EQ(r.stages[1].name, "covariance");
  ASSERT_GE(r.reported_evaluation, 0);
  EXPECT_EQ(r.history_chi_square[static_cast<std::size_t>(r.reported_evaluation)], r.statistics.chi_square);
}

// lmfit's scale_covar: the standard errors with scaling are those without,
// times sqrt(reduced chi-square), exactly (the same Jacobian).
TEST_F(FitTrust, ScaledCovarianceMultipliesTheErrorsBySqrtOfReducedChiSquare) {
  const fit::FitResult scaled = fit("scaled", single_config({{"scale_covariance", true}}));
  const fit::FitResult plain = fit("plain", single_config({{"scale_covariance", false}}));
  EXPECT_TRUE(scaled.statistics.covariance_scaled);
  EXPECT_FALSE(plain.statistics.covariance_scaled);
  const double factor = std::sqrt(scaled.statistics.reduced_chi_square);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_NEAR(scaled.parameters[k].stderr_ / plain.parameters[k].stderr_, factor, 1e-9 * factor)
        << scaled.parameters[k].name;
  }
}

// For this curve the model is close to linear in the (log) parameters over
// +-2 standard errors (0.4 % and 2 %), so the chi-square valley is quadratic
// there and the profile interval must agree with the Wald interval: each
// half-width within 15 %. Both contain the value, and the profile's cost in
// forward runs is reported.
TEST_F(FitTrust, ProfileIntervalsAgreeWithWaldOnANearlyLinearProblem) {
  std::vector<std::string> log;
  const fit::FitResult r = fit("profile", single_config({{"intervals", "profile"}}), &log);
  EXPECT_EQ(r.statistics.intervals, "profile");
  EXPECT_GT(r.statistics.profile_runs, 0);
  for (const fit::ParameterResult& p : r.parameters) {
    ASSERT_TRUE(std::isfinite(p.profile_lower) && std::isfinite(p.profile_upper)) << p.name << ": " << p.profile_note;
    EXPECT_LT(p.profile_lower, p.value);
    EXPECT_GT(p.profile_upper, p.value);
    EXPECT_NEAR((p.profile_upper - p.value) / (p.ci95_upper - p.value), 1.0, 0.15) << p.name;
    EXPECT_NEAR((p.value - p.profile_lower) / (p.value - p.ci95_lower), 1.0, 0.15) << p.name;
    EXPECT_GT(p.profile_runs, 0);
    EXPECT_TRUE(p.profile_note.empty()) << p.profile_note;
  }
  const json j = report_json(r);
  EXPECT_TRUE(j["parameters"]["hamaker.tip.A_J"]["profile95"].is_array());
  // One progress line per batch, with the budget and the best chi-square.
  int progress = 0;
  for (const std::string& line : log) progress += line.find("forward runs, best chi-square") != std::string::npos;
  EXPECT_GT(progress, 3);
}

// best_scene.json runs from the report folder and gives, bitwise, the curve
// of the scene with the fitted values set by hand.
TEST_F(FitTrust, BestSceneReproducesTheFittedCurve) {
  const fit::FitResult r = fit("best_scene", single_config({{"covariance", false}}));
  const fs::path folder = scratch_->path() / "best_scene";
  ASSERT_EQ(fit::write_best_scenes(folder.string(), r), std::vector<std::string>{(folder / "best_scene.json").string()});
  std::vector<io::SceneOverride> by_hand{{"protocol.final_height_m", json(4.3e-8)}, {"protocol.dwell_s", json(1e-9)}};
  for (const fit::ParameterResult& p : r.parameters) by_hand.push_back({p.name, json(p.value)});
  const afm::ExperimentResult expected = afm::Experiment(io::read_scene(kSingle, by_hand)).run();
  const afm::ExperimentResult replay = afm::Experiment(io::read_scene((folder / "best_scene.json").string())).run();
  ASSERT_EQ(replay.curve.size(), expected.curve.size());
  for (std::size_t i = 0; i < replay.curve.size(); ++i) {
    ASSERT_EQ(replay.curve[i].force_apparent_N, expected.curve[i].force_apparent_N) << "sample " << i;
  }
}

// A model run shorter than the measured curve (final height 38 nm instead of
// the curve's 43 nm): the report's curve knows the covered part of the
// measured axis (fit.png shades the rest), and the report warns.
TEST_F(FitTrust, TheUncoveredMeasuredRangeIsKnownAndWarned) {
  json config = single_config({{"covariance", false}});
  config["scene_overrides"]["protocol.final_height_m"] = 3.8e-8;
  config["optimizer"]["pipeline"] = json::array({{{"method", "LN_BOBYQA"}, {"max_evaluations", 2}}});
  const fit::FitResult r = fit("uncovered", config);
  ASSERT_EQ(r.curves.size(), 1u);
  const fit::CurveComparison& c = r.curves[0];
  EXPECT_EQ(c.covered_from, 0.0);
  EXPECT_LT(c.covered_to, c.axis.back());
  EXPECT_GT(c.covered_to, 0.5 * c.axis.back());
  EXPECT_TRUE(has_warning(r, "outside the simulated run"));
}

// Curves with different scenes get one file each, numbered by curve.
TEST_F(FitTrust, CurvesWithDifferentScenesGetOneBestSceneEach) {
  fit::FitResult r;
  r.best_scenes = {json{{"seed", 1}}, json{{"seed", 2}}};
  const fs::path folder = scratch_->path() / "two_scenes";
  fs::create_directories(folder);
  const std::vector<std::string> written = fit::write_best_scenes(folder.string(), r);
  EXPECT_EQ(written, (std::vector<std::string>{(folder / "best_scene_0.json").string(), (folder / "best_scene_1.json").string()}));
}

// fit --check on a configuration with two defects: the scene's retract is
// cut short (final height 59 nm instead of 62 nm), so the measured curve
// runs on beyond the model's time range; and the dimer starts 0.2 nm apart
// with necks resting at touching, storing 1/2 k d^2 = 2e-20 J (k = 1 N/m),
// above the E_crit lower bound of 1e-21 J. Both are named; the cost line
// gives the budget; nothing is written.
TEST_F(FitTrust, CheckExplainsTheCostAndWarnsBeforeTheFitRuns) {
  const fs::path folder = scratch_->path() / "check";
  fs::create_directories(folder);
  test::write_text(folder / "dimer_gap.xyz", "x,y,z\n0,0,1\n0,0,3.0142857142857143\n");
  const json config = {
      {"scene", kSource + "/data/scenes/recovery_dimer.json"},
      {"scene_overrides",
       {{"aggregate.file", (folder / "dimer_gap.xyz").string()}, {"necks.rest_length", "touching"},
        {"protocol.final_height_m", 5.9e-8}}},
      {"curves", json::array({{{"file", kSource + "/data/curves/recovery_dimer_pull.csv"}, {"axis", "time"}, {"noise_N", kNoise}}})},
      {"residual", {{"kind", "pointwise"}}},
      {"parameters", {{"necks.e_crit.value_J", {{"initial", 2.5e-19}, {"lower", 1e-21}, {"upper", 1e-18}}}}},
      {"optimizer", {{"pipeline", json::array({{{"method", "LN_BOBYQA"}, {"max_evaluations", 50}}})}}}};
  test::write_text(folder / "fit.json", config.dump(2));
  const test::RunResult r = test::run_sootfit({"fit", "--check", (folder / "fit.json").string()}, folder);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("budget: at most 54 forward runs"), std::string::npos) << r.out;  // 1 + 50 + 2*1 + 1
  EXPECT_NE(r.err.find("outside the simulated run (time_s"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("lower bound of necks.e_crit.value_J (1e-21 J) lies below the largest initial neck energy (2e-20 J)"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(folder / "report.json"));
}

}  // namespace
