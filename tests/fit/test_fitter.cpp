// The fitter end to end (suite `Fitter`): recovery of known parameters from a
// synthetic curve through every optimiser family, determinism across thread
// counts, identifiability, configuration errors, interruption of `sootfit fit`,
// the curve features and the noise estimate.
//
// The synthetic curve is the one-particle pull-off scene
// (data/scenes/single_particle_pull.json) shortened with scene overrides
// (dwell 1 ns instead of 10 ns, final height 43 nm instead of 60 nm: beyond
// 42 nm the particle is out of the substrate's cut-off and the curve carries
// no information), run once in process at the truth A_substrate = 1e-19 J,
// A_tip = 1e-18 J, plus seeded Gaussian noise of 1e-11 N: 1642 points, about
// 20 ms per forward run. The fit configurations apply the same overrides, so
// the model at the truth is exactly the noiseless curve.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sootfit/afm/experiment.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/dem/random.hpp"
#include "sootfit/fit/features.hpp"
#include "sootfit/fit/fit_config.hpp"
#include "sootfit/fit/fitter.hpp"
#include "sootfit/fit/forward_model.hpp"
#include "sootfit/fit/objective.hpp"
#include "sootfit/fit/optimizers.hpp"
#include "sootfit/fit/report.hpp"
#include "sootfit/io/scene_reader.hpp"
#include "../support/scratch.hpp"
#include "../support/subprocess.hpp"
#include "../support/synthetic_curve.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace sootfit;
using sootfit::test::RunResult;
using sootfit::test::run_sootfit;
using sootfit::test::slurp;

const std::string kScene = std::string(SOOTFIT_SOURCE_DIR) + "/data/scenes/single_particle_pull.json";

constexpr double kTruthSubstrate = 1e-19;  // J
constexpr double kTruthTip = 1e-18;        // J
constexpr double kNoise = 1e-11;           // N
constexpr std::uint64_t kNoiseSeed = 3;
const std::map<std::string, double> kShorten = {{"protocol.final_height_m", 4.3e-8}, {"protocol.dwell_s", 1e-9}};

// The data lines of a CSV (comment lines starting with '#' dropped).
std::vector<std::string> data_lines(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line[0] != '#') lines.push_back(line);
  }
  return lines;
}

const fit::ParameterResult& parameter(const fit::FitResult& r, const std::string& name) {
  for (const fit::ParameterResult& p : r.parameters) {
    if (p.name == name) return p;
  }
  throw std::runtime_error("no parameter " + name + " in the fit result");
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

class Fitter : public ::testing::Test {
 protected:
  // The synthetic curve, made once for the suite.
  static void SetUpTestSuite() {
    scratch_.emplace("fitter");
    dir_ = scratch_->path();
    curve_ = dir_ / "curve.csv";

    // The same rows as `sootfit synth` writes (see SynthWritesTheSameCurve).
    test::SyntheticCurve curve{kScene, {kShorten.begin(), kShorten.end()}, kNoise, kNoiseSeed};
    curve.values["hamaker.substrate.A_J"] = kTruthSubstrate;
    curve.values["hamaker.tip.A_J"] = kTruthTip;
    test::write_synthetic_curve(curve, curve_);
  }
  static void TearDownTestSuite() { scratch_.reset(); }

  // A fit configuration on the synthetic curve: the two Hamaker constants
  // started at x2 and x0.5 of the truth. The bounds are deliberately not
  // centred on the truth in log space (a global method's first sample is the
  // centre of the box).
  static json base_config(const json& pipeline) {
    json overrides = json::object();
    for (const auto& [key, value] : kShorten) overrides[key] = value;
    return {
        {"description", "Fitter test"},
        {"scene", kScene},
        {"scene_overrides", overrides},
        {"curves", json::array({{{"file", "../curve.csv"}, {"axis", "time"}, {"noise_N", kNoise}}})},
        {"residual", {{"kind", "pointwise"}}},
        {"parameters",
         {{"hamaker.substrate.A_J", {{"initial", 2e-19}, {"lower", 1e-20}, {"upper", 2e-18}}},
          {"hamaker.tip.A_J", {{"initial", 5e-19}, {"lower", 2e-19}, {"upper", 2e-17}}}}},
        {"optimizer", {{"threads", 2}, {"pipeline", pipeline}}},
    };
  }

  // Writes dir_/<name>/fit.json and returns its path.
  static std::string write_config(const std::string& name, const json& config) {
    const fs::path folder = dir_ / name;
    fs::create_directories(folder);
    const fs::path path = folder / "fit.json";
    std::ofstream(path) << config.dump(2) << "\n";
    return path.string();
  }

  static fit::FitResult fit(const std::string& name, const json& config, int threads = 0) {
    const fit::FitConfig c = fit::read_fit_config(write_config(name, config));
    fit::FitOptions options;
    options.threads = threads;
    return fit::run_fit(c, options);
  }

  // The InputError message of reading a configuration; fails the test when it
  // reads without error.
  static std::string config_error(const std::string& name, const json& config) {
    const std::string path = write_config(name, config);
    try {
      fit::read_fit_config(path);
    } catch (const InputError& e) {
      return e.what();
    }
    ADD_FAILURE() << "read_fit_config accepted " << path << ":\n" << config.dump(2);
    return "";
  }

  // A ceres-ending pipeline reports the covariance: the truth must lie within
  // 3 standard errors of each estimate.
  static void expect_within_3_stderr(const fit::FitResult& r) {
    for (const auto& [name, truth] : {std::pair{"hamaker.substrate.A_J", kTruthSubstrate}, std::pair{"hamaker.tip.A_J", kTruthTip}}) {
      const fit::ParameterResult& p = parameter(r, name);
      ASSERT_TRUE(p.identifiable) << name;
      ASSERT_TRUE(std::isfinite(p.stderr_) && p.stderr_ > 0) << name << " has no standard error";
      EXPECT_LT(std::abs(p.value - truth), 3.0 * p.stderr_)
          << name << " = " << p.value << " +- " << p.stderr_ << ", truth " << truth;
      // And the error bar is meaningful (a few % at most for this curve), not a huge one that always passes.
      EXPECT_LT(p.stderr_, 0.05 * truth) << name;
    }
    EXPECT_TRUE(r.statistics.complete) << r.statistics.termination;
    EXPECT_NEAR(r.statistics.reduced_chi_square, 1.0, 0.15);
  }

  // An NLopt-only pipeline: within 2 % of the truth (tolerance on value/truth,
  // each parameter). With this noise realisation (seed 3) the least-squares
  // optimum found by Ceres lies 0.4 % (A_substrate) and 0.2 % (A_tip) from
  // the truth, and the derivative-free methods stop within about 1 % of it
  // (their stopping rule is a relative change of chi-square of 1e-5). The
  // standard errors are 0.4 % and 2 %: for A_tip the band is about one
  // standard error, so it checks that the optimiser got to the optimum; it
  // does rely on this fixed noise realisation.
  static void expect_within_2_percent(const fit::FitResult& r) {
    for (const auto& [name, truth] : {std::pair{"hamaker.substrate.A_J", kTruthSubstrate}, std::pair{"hamaker.tip.A_J", kTruthTip}}) {
      const fit::ParameterResult& p = parameter(r, name);
      EXPECT_NEAR(p.value / truth, 1.0, 0.02) << name << " = " << p.value << ", truth " << truth;
    }
    EXPECT_TRUE(r.statistics.complete) << r.statistics.termination;
    EXPECT_NEAR(r.statistics.reduced_chi_square, 1.0, 0.15);
  }

  static std::optional<test::ScratchDir> scratch_;
  static fs::path dir_;
  static fs::path curve_;
};

std::optional<test::ScratchDir> Fitter::scratch_;
fs::path Fitter::dir_;
fs::path Fitter::curve_;

// `sootfit synth` with the truth and the same seed writes exactly the rows the
// suite's in-process generator wrote: the documented way to make a test curve
// gives the same data.
TEST_F(Fitter, SynthWritesTheSameCurve) {
  const fs::path out = dir_ / "synth.csv";
  std::vector<std::string> args{"synth", kScene};
  for (const auto& [key, value] : kShorten) {
    std::ostringstream v;
    v << std::setprecision(17) << value;
    args.insert(args.end(), {"--set", key + "=" + v.str()});
  }
  args.insert(args.end(), {"--set", "hamaker.substrate.A_J=1e-19", "--set", "hamaker.tip.A_J=1e-18", "--noise", "1e-11",
                           "--seed", "3", "-o", out.string()});
  const RunResult r = run_sootfit(args, dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<std::string> synth = data_lines(out), ours = data_lines(curve_);
  ASSERT_EQ(synth.size(), ours.size());
  EXPECT_EQ(synth.front(), "time_s,displacement_m,force_N");
  EXPECT_EQ(synth, ours);
}

// --blind keeps the truth out of the curve file (the same data rows, a header
// without the values), and --truth-out writes it apart.
TEST_F(Fitter, SynthBlindLeavesTheTruthOutOfTheCurve) {
  const fs::path out = dir_ / "blind.csv", truth = dir_ / "truth.json";
  const RunResult r = run_sootfit({"synth", kScene, "--set", "hamaker.tip.A_J=1.5e-18", "--noise", "1e-11", "--seed", "3",
                                   "--blind", "--truth-out", truth.string(), "-o", out.string()},
                                  dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string text = slurp(out);
  EXPECT_EQ(text.find("1.5e-18"), std::string::npos) << text.substr(0, 300);
  EXPECT_EQ(text.find("--seed"), std::string::npos);
  EXPECT_NE(text.find("--blind"), std::string::npos);
  const json t = json::parse(slurp(truth));
  EXPECT_EQ(t["set"]["hamaker.tip.A_J"].get<double>(), 1.5e-18);
  EXPECT_EQ(t["noise_N"].get<double>(), 1e-11);
  EXPECT_EQ(t["seed"].get<int>(), 3);
}

// Recovery of the two Hamaker constants (started at x2 and x0.5) through each
// optimiser family, with small budgets.
TEST_F(Fitter, RecoversTwoParametersWithCeres) {
  const fit::FitResult r = fit("ceres", base_config(json::array({{{"method", "ceres"}, {"relative_step", 0.001}}})));
  EXPECT_EQ(r.statistics.method, "ceres");
  expect_within_3_stderr(r);
}

TEST_F(Fitter, RecoversTwoParametersWithBobyqa) {
  const fit::FitResult r =
      fit("bobyqa", base_config(json::array({{{"method", "LN_BOBYQA"}, {"max_evaluations", 150}, {"tolerance", 1e-5}}})));
  EXPECT_EQ(r.statistics.method, "LN_BOBYQA");
  expect_within_2_percent(r);
}

TEST_F(Fitter, RecoversTwoParametersWithSubplex) {
  const fit::FitResult r =
      fit("sbplx", base_config(json::array({{{"method", "LN_SBPLX"}, {"max_evaluations", 200}, {"tolerance", 1e-5}}})));
  EXPECT_EQ(r.statistics.method, "LN_SBPLX");
  expect_within_2_percent(r);
}

TEST_F(Fitter, RecoversTwoParametersWithDirectThenCeres) {
  const fit::FitResult r = fit("direct_ceres", base_config(json::array({{{"method", "GN_DIRECT_L"}, {"max_evaluations", 30}},
                                                                       {{"method", "ceres"}}})));
  EXPECT_EQ(r.statistics.method, "GN_DIRECT_L -> ceres");
  expect_within_3_stderr(r);
}

// GN_CRS2_LM needs its initial population (30 points in 2-D) and some steps
// beyond it: with a budget of 40 its best point lies in the basin of a local
// minimum (A_tip ~ 2.3e-19 J, too weak a tip to lift the particle off the
// substrate; chi-square ~5500 against ~1640) where BOBYQA then stays. With
// 100 evaluations it ends in the right basin, and BOBYQA refines.
TEST_F(Fitter, RecoversTwoParametersWithCrsThenBobyqa) {
  const fit::FitResult r =
      fit("crs_bobyqa", base_config(json::array({{{"method", "GN_CRS2_LM"}, {"max_evaluations", 100}, {"seed", 1}},
                                                 {{"method", "LN_BOBYQA"}, {"max_evaluations", 150}, {"tolerance", 1e-5}}})));
  EXPECT_EQ(r.statistics.method, "GN_CRS2_LM -> LN_BOBYQA");
  expect_within_2_percent(r);
}

// The same fit with 1 and 2 threads: every parallel batch (the multistart
// BOBYQA runs, the Ceres Jacobians, the covariance) stores its results by
// index and records them in a fixed order, so the parameter values must be
// bitwise identical and the number of forward runs the same. The seeded
// global stage is included too. (The stop is early: the result is
// incomplete, which does not matter here.)
TEST_F(Fitter, ResultDoesNotDependOnThreadCount) {
  const json config = base_config(json::array({{{"method", "GN_CRS2_LM"}, {"max_evaluations", 10}, {"seed", 5}},
                                               {{"method", "LN_BOBYQA"}, {"starts", 2}, {"max_evaluations", 15}, {"seed", 2}},
                                               {{"method", "ceres"}, {"max_iterations", 2}, {"relative_step", 0.001}}}));
  const fit::FitResult one = fit("threads", config, 1);
  const fit::FitResult two = fit("threads", config, 2);
  ASSERT_EQ(one.parameters.size(), two.parameters.size());
  for (std::size_t k = 0; k < one.parameters.size(); ++k) {
    EXPECT_EQ(one.parameters[k].value, two.parameters[k].value) << one.parameters[k].name;  // bitwise
    const double a = one.parameters[k].stderr_, b = two.parameters[k].stderr_;
    EXPECT_TRUE(a == b || (std::isnan(a) && std::isnan(b))) << one.parameters[k].name << ": " << a << " vs " << b;
  }
  EXPECT_EQ(one.statistics.n_evaluations, two.statistics.n_evaluations);
  EXPECT_EQ(one.statistics.chi_square, two.statistics.chi_square);
  EXPECT_EQ(one.history_chi_square, two.history_chi_square);
  EXPECT_GT(one.statistics.n_evaluations, 10 + 2 * 10);  // the multistart really ran two starts
}

// tip.contact.rolling.mu cannot change this curve: the tip sits exactly above
// the particle and only pulls vertically, so no rolling torque ever arises
// and the Coulomb limit is never reached (checked: `sootfit synth` with
// tip.contact.rolling.mu = 0.9 instead of 0.1 writes the same numbers). Its
// Jacobian column is zero, so the covariance must name it as not identifiable
// (no standard error) while the substrate Hamaker constant, fitted with it,
// is still recovered with its error bar.
TEST_F(Fitter, MarksAParameterTheCurveIsBlindToAsNotIdentifiable) {
  json config = base_config(json::array({{{"method", "ceres"}}}));
  config["parameters"] = {{"hamaker.substrate.A_J", {{"initial", 2e-19}, {"lower", 1e-20}, {"upper", 2e-18}}},
                          {"tip.contact.rolling.mu", {{"initial", 0.3}, {"lower", 0.01}, {"upper", 1.0}}}};
  const fit::FitResult r = fit("blind", config);

  const fit::ParameterResult& mu = parameter(r, "tip.contact.rolling.mu");
  EXPECT_FALSE(mu.identifiable);
  EXPECT_TRUE(std::isnan(mu.stderr_));
  bool warned = false;
  for (const std::string& w : r.warnings) {
    if (contains(w, "not identifiable from these data") && contains(w, "tip.contact.rolling.mu")) {
      warned = true;
      EXPECT_FALSE(contains(w, "hamaker.substrate.A_J")) << w;
    }
  }
  EXPECT_TRUE(warned) << "no warning naming tip.contact.rolling.mu as not identifiable";

  const fit::ParameterResult& a = parameter(r, "hamaker.substrate.A_J");
  EXPECT_TRUE(a.identifiable);
  ASSERT_TRUE(std::isfinite(a.stderr_) && a.stderr_ > 0);
  EXPECT_LT(std::abs(a.value - kTruthSubstrate), 3.0 * a.stderr_) << a.value << " +- " << a.stderr_;
}

// statistics.chi_square is documented (fit_result.hpp, report.md) as the
// chi-square of the fit, whose parameters are reported; with the pointwise
// residual it must equal the sum of the squared residuals of the reported
// curves, which are simulated at the reported parameters.
//
// Regression test: the covariance evaluates and records 1 + 2n more points
// around the reported point u (u and u +- step in each direction). The
// statistics used to read objective.best() again after it (src/fit/fitter.cpp
// before c4db2d8), so whenever a perturbed point was lower than u -- certain
// for a fit stopped away from the optimum -- chi_square, reduced chi-square,
// AIC and BIC described a point that was not the reported one (here 23264
// reported against 24154 at the reported parameters). BOBYQA is stopped after
// 3 evaluations, far from the optimum, so that the covariance's downhill
// point at u + 0.01 is lower than u.
TEST_F(Fitter, ReportedChiSquareBelongsToTheReportedParameters) {
  const fit::FitResult r = fit("chi_square", base_config(json::array({{{"method", "LN_BOBYQA"}, {"max_evaluations", 3}}})));
  ASSERT_EQ(r.curves.size(), 1u);
  double sum = 0.0;
  for (double v : r.curves.front().residual) sum += v * v;
  EXPECT_NEAR(r.statistics.chi_square, sum, 1e-9 * sum)
      << "statistics.chi_square is not the chi-square of the reported parameters";
}

// With a robust loss every stage minimises sum rho(r_i^2) (Ceres through its
// LossFunction, NLopt through robust_loss), so the point a stage returns
// must be, among the evaluations it made, the one with the lowest robust
// cost. The curve: the synthetic one with every 40th point raised by 60 sigma
// (41 one-sided outliers); Cauchy loss of scale 3 sigma; start x2 / x0.5.
//
// Regression test: both stages return objective.best(), and
// Objective::record used to rank evaluations by the plain chi-square sum r_i^2
// (before c4db2d8). With outliers the lowest plain chi-square among the
// evaluated points is an outlier-dragged point, not the robust optimum, so
// the configured "loss" had little effect on the reported parameters: BOBYQA
// had evaluated (1.004e-19, 0.975e-18) J at Cauchy cost 3609 but returned
// (0.923e-19, 0.475e-18) J at cost 5610.
TEST_F(Fitter, RobustLossStageReturnsItsRobustOptimum) {
  {
    std::ifstream in(curve_);
    std::ofstream out(dir_ / "outliers.csv");
    out << std::setprecision(17);
    int k = 0;
    for (std::string line; std::getline(in, line);) {
      if (line.empty() || line[0] == '#' || line[0] == 't') {
        out << line << '\n';
        continue;
      }
      const std::size_t comma = line.rfind(',');
      double f = std::stod(line.substr(comma + 1));
      if (k++ % 40 == 6) f += 60.0 * kNoise;
      out << line.substr(0, comma + 1) << f << '\n';
    }
  }
  json config = base_config(json::array({{{"method", "ceres"}}}));
  config["curves"][0]["file"] = "../outliers.csv";
  config["residual"] = {{"kind", "pointwise"}, {"loss", "cauchy"}, {"loss_scale", 3.0}};
  const fit::FitConfig c = fit::read_fit_config(write_config("robust", config));
  const fit::ForwardModel model(c);
  auto robust = [](const Eigen::VectorXd& r) {
    double sum = 0.0;
    for (Eigen::Index i = 0; i < r.size(); ++i) sum += fit::robust_loss("cauchy", 3.0, r[i] * r[i]);
    return sum;
  };

  fit::StageSpec ceres;
  ceres.method = "ceres";
  fit::StageSpec bobyqa;
  bobyqa.method = "LN_BOBYQA";
  bobyqa.max_evaluations = 80;
  bobyqa.tolerance = 1e-5;
  for (const fit::StageSpec& stage : {ceres, bobyqa}) {
    fit::Objective objective(model, 2, nullptr);
    const Eigen::VectorXd start = c.parameters.initial_scaled();
    objective.evaluate(start);
    const fit::StageResult result = stage.method == "ceres" ? fit::run_ceres_stage(objective, stage, c.residual, start)
                                                            : fit::run_nlopt_stage(objective, stage, c.residual, start);
    double lowest = std::numeric_limits<double>::infinity(), returned = lowest;
    Eigen::VectorXd lowest_at;
    for (const fit::Evaluation& e : objective.history()) {
      const double cost = robust(e.residuals);
      if (cost < lowest) {
        lowest = cost;
        lowest_at = e.scaled;
      }
      if (e.scaled == result.best_scaled) returned = std::min(returned, cost);
    }
    const Eigen::VectorXd a = c.parameters.physical(result.best_scaled), b = c.parameters.physical(lowest_at);
    EXPECT_EQ(returned, lowest) << stage.method << " returned (A_substrate, A_tip) = (" << a[0] << ", " << a[1]
                                << ") J with Cauchy cost " << returned << ", but its evaluation at (" << b[0] << ", "
                                << b[1] << ") J has the lower cost " << lowest;
  }
}

// ---- configuration errors: each a sootfit::InputError naming the file and the key.

TEST_F(Fitter, RejectsAnUnknownParameterName) {
  json config = base_config(json::array({{{"method", "ceres"}}}));
  config["parameters"]["hamaker.substrat.A_J"] = {{"lower", 1e-20}, {"upper", 1e-18}};
  const std::string path = (dir_ / "unknown_parameter" / "fit.json").string();
  const std::string message = config_error("unknown_parameter", config);
  EXPECT_TRUE(contains(message, path)) << message;
  EXPECT_TRUE(contains(message, "parameters.hamaker.substrat.A_J")) << message;
  EXPECT_TRUE(contains(message, "unknown parameter")) << message;
  // One letter away from a number of the scene: it is suggested.
  EXPECT_TRUE(contains(message, "did you mean hamaker.substrate.A_J?")) << message;
}

// A key the scene reads only in another mode says which; the fitted offset
// points to fit_offset.
TEST_F(Fitter, UnknownParameterNamesTheModeOrTheOffsetKey) {
  json config = base_config(json::array({{{"method", "ceres"}}}));
  config["parameters"]["cantilever.k_c_N_m"] = {{"lower", 1e-3}, {"upper", 1e-2}};
  std::string message = config_error("mode_only_parameter", config);
  EXPECT_TRUE(contains(message, "cantilever.k_c_N_m is read only with cantilever.mode \"coupled\"")) << message;
  config["parameters"].erase("cantilever.k_c_N_m");
  config["parameters"]["curves.0.offset_m"] = {{"lower", -1e-9}, {"upper", 1e-9}};
  message = config_error("offset_parameter", config);
  EXPECT_TRUE(contains(message, "fitted with \"fit_offset\" on that curve")) << message;
}

// A bad value the configuration puts into the scene is reported at the scene
// key, as set by the configuration (the scene file's line would mislead).
TEST_F(Fitter, NamesTheConfigurationForABadValueItSetsInTheScene) {
  json config = base_config(json::array({{{"method", "ceres"}}}));
  config["scene_overrides"]["contact.normal.k_N_m"] = -3.0;
  const std::string path = write_config("bad_override", config);
  try {
    fit::run_fit(fit::read_fit_config(path), fit::FitOptions{});
    ADD_FAILURE() << "a negative normal stiffness was accepted";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_TRUE(contains(message, "key 'contact.normal.k_N_m' (set by " + path + ")")) << message;
    EXPECT_TRUE(contains(message, "> 0")) << message;
  }
}

TEST_F(Fitter, RejectsReversedBounds) {
  json config = base_config(json::array({{{"method", "ceres"}}}));
  config["parameters"]["hamaker.tip.A_J"] = {{"initial", 5e-19}, {"lower", 2e-17}, {"upper", 2e-19}};
  const std::string message = config_error("reversed_bounds", config);
  EXPECT_TRUE(contains(message, (dir_ / "reversed_bounds" / "fit.json").string())) << message;
  EXPECT_TRUE(contains(message, "parameters.hamaker.tip.A_J.upper")) << message;
  EXPECT_TRUE(contains(message, "bounds reversed")) << message;
}

// The message must also say which value is outside which bounds, legibly.
// (Regression: the numbers used to be formatted with std::to_string, "%f",
// so SI-scale values printed as "start value 0.000000 lies outside the bounds
// [0.000000, 0.000000]".)
TEST_F(Fitter, RejectsAStartOutsideTheBounds) {
  json config = base_config(json::array({{{"method", "ceres"}}}));
  config["parameters"]["hamaker.tip.A_J"]["initial"] = 5e-17;
  const std::string message = config_error("start_outside", config);
  EXPECT_TRUE(contains(message, (dir_ / "start_outside" / "fit.json").string())) << message;
  EXPECT_TRUE(contains(message, "parameters.hamaker.tip.A_J.initial")) << message;
  EXPECT_TRUE(contains(message, "outside the bounds")) << message;
  EXPECT_TRUE(contains(message, "5e-17") && contains(message, "2e-19") && contains(message, "2e-17"))
      << "the message does not show the start value and the bounds: " << message;
}

TEST_F(Fitter, RejectsAMissingCurveFile) {
  json config = base_config(json::array({{{"method", "ceres"}}}));
  config["curves"][0]["file"] = "no_such_curve.csv";
  const std::string message = config_error("missing_curve", config);
  EXPECT_TRUE(contains(message, (dir_ / "missing_curve" / "fit.json").string())) << message;
  EXPECT_TRUE(contains(message, "curves.0.file")) << message;
  EXPECT_TRUE(contains(message, "no_such_curve.csv")) << message;
}

TEST_F(Fitter, RejectsLogScaleWithoutAPositiveLowerBound) {
  json config = base_config(json::array({{{"method", "ceres"}}}));
  config["parameters"]["hamaker.tip.A_J"] = {{"initial", 5e-19}, {"lower", 0.0}, {"upper", 2e-17}, {"scale", "log"}};
  const std::string message = config_error("log_scale", config);
  EXPECT_TRUE(contains(message, (dir_ / "log_scale" / "fit.json").string())) << message;
  EXPECT_TRUE(contains(message, "parameters.hamaker.tip.A_J.scale")) << message;
  EXPECT_TRUE(contains(message, "positive lower bound")) << message;
}

TEST_F(Fitter, RejectsAnUnknownOptimizerMethod) {
  const std::string message = config_error("unknown_method", base_config(json::array({{{"method", "LN_BOBYQ"}}})));
  EXPECT_TRUE(contains(message, (dir_ / "unknown_method" / "fit.json").string())) << message;
  EXPECT_TRUE(contains(message, "optimizer.pipeline.0.method")) << message;
  EXPECT_TRUE(contains(message, "LN_BOBYQ")) << message;
}

TEST_F(Fitter, RejectsAnEmptyPipeline) {
  const std::string message = config_error("empty_pipeline", base_config(json::array()));
  EXPECT_TRUE(contains(message, (dir_ / "empty_pipeline" / "fit.json").string())) << message;
  EXPECT_TRUE(contains(message, "optimizer.pipeline")) << message;
}

// The keys of the trust features are checked like the others: a multistart
// needs K >= 2 starts; `local` exists only on a multistart stage; profile
// intervals need the covariance; intervals is "wald" or "profile".
TEST_F(Fitter, RejectsBadMultistartAndIntervalKeys) {
  std::string m = config_error("one_start", base_config(json::array({{{"method", "multistart"}, {"starts", 1}}})));
  EXPECT_TRUE(contains(m, "optimizer.pipeline.0.starts")) << m;
  m = config_error("local_on_ceres", base_config(json::array({{{"method", "ceres"}, {"local", "ceres"}}})));
  EXPECT_TRUE(contains(m, "optimizer.pipeline.0")) << m;
  EXPECT_TRUE(contains(m, "local")) << m;
  m = config_error("bad_local", base_config(json::array({{{"method", "multistart"}, {"local", "GN_DIRECT_L"}}})));
  EXPECT_TRUE(contains(m, "optimizer.pipeline.0.local")) << m;
  json config = base_config(json::array({{{"method", "ceres"}}}));
  config["optimizer"]["intervals"] = "profile";
  config["optimizer"]["covariance"] = false;
  m = config_error("profile_without_covariance", config);
  EXPECT_TRUE(contains(m, "optimizer.intervals")) << m;
  EXPECT_TRUE(contains(m, "\"covariance\": true")) << m;
  config["optimizer"].erase("covariance");
  config["optimizer"]["intervals"] = "bootstrap";
  m = config_error("unknown_intervals", config);
  EXPECT_TRUE(contains(m, "optimizer.intervals")) << m;
}

// A grid stage evaluates every node of the scaled box, bounds included (3 x 3
// here: the log bounds and their geometric mean), before the local stage;
// its profile intervals (optimizer.intervals "grid") contain the fitted values
// and reach report.json as profile95, with no runs of their own.
TEST_F(Fitter, GridStageRunsEveryNodeAndGivesProfileIntervals) {
  json config = base_config(json::array({{{"method", "grid"}, {"points_per_axis", 3}},
                                         {{"method", "LN_BOBYQA"}, {"max_evaluations", 40}, {"tolerance", 1e-5}}}));
  config["optimizer"]["intervals"] = "grid";
  const fit::FitResult r = fit("grid", config);
  EXPECT_EQ(r.statistics.method, "grid -> LN_BOBYQA");
  EXPECT_EQ(r.statistics.intervals, "grid");
  ASSERT_GE(r.history_parameters.size(), 10u);
  const std::vector<double> substrate = {1e-20, std::sqrt(1e-20 * 2e-18), 2e-18}, tip = {2e-19, std::sqrt(2e-19 * 2e-17), 2e-17};
  for (int i = 0; i < 9; ++i) {  // after the start point, first parameter slowest
    const std::vector<double>& x = r.history_parameters[static_cast<std::size_t>(1 + i)];
    EXPECT_NEAR(x[0] / substrate[static_cast<std::size_t>(i / 3)], 1.0, 1e-12) << i;
    EXPECT_NEAR(x[1] / tip[static_cast<std::size_t>(i % 3)], 1.0, 1e-12) << i;
  }
  for (const fit::ParameterResult& p : r.parameters) {
    EXPECT_LE(p.profile_lower, p.value) << p.name;
    EXPECT_GE(p.profile_upper, p.value) << p.name;
    EXPECT_EQ(p.profile_runs, 0);
  }
  EXPECT_EQ(r.statistics.profile_runs, 0);
  const json j = fit::report_json(r);
  EXPECT_TRUE(j["parameters"]["hamaker.tip.A_J"]["profile95"].is_array());
  EXPECT_EQ(j["statistics"]["intervals"], "grid");
}

// A grid stage takes points_per_axis (>= 2) and no budget key (its size is
// its budget); grid intervals need a grid stage in the pipeline.
TEST_F(Fitter, RejectsBadGridKeys) {
  std::string m = config_error("grid_one_point", base_config(json::array({{{"method", "grid"}, {"points_per_axis", 1}}})));
  EXPECT_TRUE(contains(m, "optimizer.pipeline.0.points_per_axis")) << m;
  m = config_error("grid_budget", base_config(json::array({{{"method", "grid"}, {"max_evaluations", 10}}})));
  EXPECT_TRUE(contains(m, "max_evaluations")) << m;
  m = config_error("grid_too_large", base_config(json::array({{{"method", "grid"}, {"points_per_axis", 1000}}})));
  EXPECT_TRUE(contains(m, "points_per_axis")) << m;
  json config = base_config(json::array({{{"method", "ceres"}}}));
  config["optimizer"]["intervals"] = "grid";
  m = config_error("grid_intervals_without_grid", config);
  EXPECT_TRUE(contains(m, "optimizer.intervals")) << m;
  EXPECT_TRUE(contains(m, "grid stage")) << m;
}

// optimizer.covariance_step sets the covariance's difference step: its runs
// lie at u +- step around the reported point, so with log parameters each
// perturbed value is the reported one times e^(+-0.25), whatever the last
// stage (here BOBYQA, whose default would be 0.01). Out of (0, 1] it is refused.
TEST_F(Fitter, CovarianceStepSetsTheDifferenceStep) {
  json config = base_config(json::array({{{"method", "LN_BOBYQA"}, {"max_evaluations", 3}}}));
  config["optimizer"]["covariance_step"] = 0.25;
  const fit::FitResult r = fit("covariance_step", config);
  const auto covariance = std::find_if(r.stages.begin(), r.stages.end(),
                                       [](const fit::FitResult::Stage& s) { return s.name == "covariance"; });
  ASSERT_NE(covariance, r.stages.end());
  const std::vector<double>& centre = r.history_parameters[static_cast<std::size_t>(r.reported_evaluation)];
  int at_step = 0;
  for (std::size_t e = static_cast<std::size_t>(covariance->first_evaluation); e < r.history_parameters.size(); ++e) {
    for (std::size_t k = 0; k < centre.size(); ++k) {
      const double ratio = r.history_parameters[e][k] / centre[k];
      if (std::abs(ratio - std::exp(0.25)) < 1e-9 || std::abs(ratio - std::exp(-0.25)) < 1e-9) ++at_step;
    }
  }
  EXPECT_EQ(at_step, 4);  // two parameters, two sides each
  config["optimizer"]["covariance_step"] = 0.0;
  EXPECT_TRUE(contains(config_error("covariance_step_zero", config), "optimizer.covariance_step"));
}

// An unknown feature name must be refused like every other configuration
// error: by read_fit_config (fit_config.hpp: "Reads and checks a fit
// configuration; bad input throws InputError naming the file, the key and
// what was expected"), with the file and residual.features in the message.
//
// (Regression: read_fit_config used to accept unknown names; they were only
// refused when the ForwardModel was built, after the curve had been read, with
// the literal file "fit configuration" instead of the configuration's path.)
TEST_F(Fitter, RejectsAnUnknownFeatureName) {
  json config = base_config(json::array({{{"method", "ceres"}}}));
  config["residual"] = {{"kind", "features"}, {"features", {"max_pull_force_N", "pull_off_force_N"}}};
  const std::string message = config_error("unknown_feature", config);
  EXPECT_TRUE(contains(message, (dir_ / "unknown_feature" / "fit.json").string())) << message;
  EXPECT_TRUE(contains(message, "residual.features")) << message;
  EXPECT_TRUE(contains(message, "pull_off_force_N")) << message;
  EXPECT_TRUE(contains(message, "max_pull_force_N")) << "the known names are listed: " << message;
}

// On a time axis the integral of the pull force over the axis is an impulse
// (N s) and the span of the detachment a duration (s), so those features are
// impulse_of_detachment_N_s and detachment_duration_s there. The
// displacement names are refused on a time axis, in feature_sigmas and in
// features, with the name the feature has on that axis.
TEST_F(Fitter, RejectsADisplacementFeatureNameOnATimeAxis) {
  json config = base_config(json::array({{{"method", "ceres"}}}));
  config["residual"] = {{"kind", "features"},
                        {"features", {"max_pull_force_N", "impulse_of_detachment_N_s"}},
                        {"feature_sigmas", {{"work_of_detachment_J", 1e-19}}}};
  std::string message = config_error("time_axis_sigma", config);
  EXPECT_TRUE(contains(message, (dir_ / "time_axis_sigma" / "fit.json").string())) << message;
  EXPECT_TRUE(contains(message, "residual.feature_sigmas.work_of_detachment_J")) << message;
  EXPECT_TRUE(contains(message, "on a time axis this feature is impulse_of_detachment_N_s")) << message;

  config["residual"] = {{"kind", "features"}, {"features", {"max_pull_force_N", "detachment_distance_m"}}};
  message = config_error("time_axis_feature", config);
  EXPECT_TRUE(contains(message, (dir_ / "time_axis_feature" / "fit.json").string())) << message;
  EXPECT_TRUE(contains(message, "residual.features")) << message;
  EXPECT_TRUE(contains(message, "on a time axis this feature is detachment_duration_s")) << message;
}

// And conversely: the time names are refused on a displacement axis.
TEST_F(Fitter, RejectsATimeFeatureNameOnADisplacementAxis) {
  json config = base_config(json::array({{{"method", "ceres"}}}));
  config["curves"][0] = {{"file", "../curve.csv"}, {"axis", "displacement"}, {"noise_N", kNoise}};
  config["residual"] = {{"kind", "features"},
                        {"features", {"detachment_distance_m"}},
                        {"feature_sigmas", {{"detachment_duration_s", 1e-9}}}};
  std::string message = config_error("displacement_axis_sigma", config);
  EXPECT_TRUE(contains(message, (dir_ / "displacement_axis_sigma" / "fit.json").string())) << message;
  EXPECT_TRUE(contains(message, "residual.feature_sigmas.detachment_duration_s")) << message;
  EXPECT_TRUE(contains(message, "on a displacement axis this feature is detachment_distance_m")) << message;

  config["residual"] = {{"kind", "features"}, {"features", {"impulse_of_detachment_N_s"}}};
  message = config_error("displacement_axis_feature", config);
  EXPECT_TRUE(contains(message, "residual.features")) << message;
  EXPECT_TRUE(contains(message, "on a displacement axis this feature is work_of_detachment_J")) << message;
}

// With curves on both axes a feature whose name follows the axis is listed
// under both names, and each curve is compared by the names of its axis
// (one residual each here). Listing one name only is refused, naming the
// curve and the missing name. The displacement curve is a short monotonic
// table: the forward model reads it, nothing is simulated.
TEST_F(Fitter, CurvesOnBothAxesUseTheNamesOfTheirAxis) {
  std::ofstream(dir_ / "displacement.csv") << "displacement_m,force_N\n0,0\n1e-9,-1e-10\n2e-9,-2e-10\n3e-9,0\n";
  json config = base_config(json::array({{{"method", "ceres"}}}));
  config["curves"].push_back({{"file", "../displacement.csv"}, {"axis", "displacement"}, {"noise_N", kNoise}});
  config["residual"] = {{"kind", "features"}, {"features", {"work_of_detachment_J"}}};
  const std::string message = config_error("both_axes_one_name", config);
  EXPECT_TRUE(contains(message, "residual.features")) << message;
  EXPECT_TRUE(contains(message, "curve 0 is on a time axis")) << message;
  EXPECT_TRUE(contains(message, "impulse_of_detachment_N_s")) << message;

  config["residual"]["features"] = {"work_of_detachment_J", "impulse_of_detachment_N_s"};
  const fit::FitConfig c = fit::read_fit_config(write_config("both_axes", config));
  const fit::ForwardModel model(c);
  EXPECT_EQ(model.curve(0).residual_features, std::vector<std::string>{"impulse_of_detachment_N_s"});
  EXPECT_EQ(model.curve(1).residual_features, std::vector<std::string>{"work_of_detachment_J"});
  EXPECT_EQ(model.residual_count(0), 1u);
  EXPECT_EQ(model.residual_count(1), 1u);
  // Trapezoids of the pull 0, 0.1, 0.2, 0 nN over 1 nm steps: (0.05 + 0.15 + 0.1) nN x 1 nm.
  EXPECT_NEAR(model.curve(1).features.at("work_of_detachment_J"), 3e-19, 1e-30);
}

// A feature fit of the synthetic pull-off curve on its time axis, run by
// `sootfit fit` (4 BOBYQA runs, no covariance): every report lists the
// features under their time names, and the displacement names appear
// nowhere. The impulse has its given scale, the duration its default one.
// report.h5 stores the names as variable-length strings, whose bytes are
// in the file as they are, so the file's bytes are searched.
TEST_F(Fitter, FeatureFitOnATimeAxisReportsTheTimeNames) {
  json config = base_config(json::array({{{"method", "LN_BOBYQA"}, {"max_evaluations", 4}}}));
  config["residual"] = {{"kind", "features"},
                        {"features", {"max_pull_force_N", "impulse_of_detachment_N_s", "detachment_duration_s"}},
                        {"feature_sigmas", {{"impulse_of_detachment_N_s", 1e-19}}}};
  config["optimizer"]["covariance"] = false;
  const std::string path = write_config("time_features", config);
  const fs::path folder = dir_ / "time_features";
  const RunResult r = run_sootfit({"fit", path, "-q"}, folder);
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 4) << "exit code " << r.exit_code << ": " << r.err;

  const json report = json::parse(slurp(folder / "report.json"));
  EXPECT_EQ(report.at("statistics").at("n_data"), 3);
  std::map<std::string, json> features;
  for (const json& f : report.at("features")) features[f.at("name").get<std::string>()] = f;
  std::vector<std::string> names;
  for (const auto& [name, f] : features) names.push_back(name);
  std::vector<std::string> expected = fit::feature_names(fit::AxisMapping::Time);
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(names, expected);
  ASSERT_TRUE(features.count("impulse_of_detachment_N_s") && features.count("detachment_duration_s"));
  EXPECT_EQ(features.at("impulse_of_detachment_N_s").at("sigma"), 1e-19);
  const double duration = features.at("detachment_duration_s").at("measured").get<double>();
  EXPECT_GT(duration, 1e-9) << "the particle is pulled for some nanoseconds";
  EXPECT_LT(duration, std::stod(data_lines(curve_).back())) << "no longer than the run";
  EXPECT_DOUBLE_EQ(features.at("detachment_duration_s").at("sigma").get<double>(),
                   fit::default_feature_sigma("detachment_duration_s", duration, kNoise));

  const std::string md = slurp(folder / "report.md"), h5 = slurp(folder / "report.h5");
  for (const std::string& name : {"impulse_of_detachment_N_s", "detachment_duration_s"}) {
    EXPECT_TRUE(contains(md, name)) << name << " is not in report.md";
    EXPECT_TRUE(contains(h5, name)) << name << " is not in report.h5";
  }
  for (const std::string& name : {"work_of_detachment_J", "detachment_distance_m"}) {
    EXPECT_FALSE(contains(slurp(folder / "report.json"), name)) << name << " is in report.json";
    EXPECT_FALSE(contains(md, name)) << name << " is in report.md";
    EXPECT_FALSE(contains(h5, name)) << name << " is in report.h5";
  }
}

// `sootfit fit` maps a configuration error to exit code 2 with the message on stderr.
TEST_F(Fitter, CliExitsWithCode2OnAnUnknownParameter) {
  json config = base_config(json::array({{{"method", "ceres"}}}));
  config["parameters"]["contact.sliding.muu"] = {{"lower", 0.0}, {"upper", 1.0}};
  const std::string path = write_config("cli_unknown_parameter", config);
  const RunResult r = run_sootfit({"fit", path, "-q"}, dir_ / "cli_unknown_parameter");
  ASSERT_GE(r.exit_code, 0) << "killed by a signal";
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "parameters.contact.sliding.muu")) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "cli_unknown_parameter" / "report.json"));
}

// SIGINT during a long fit (a GN_DIRECT_L stage with a budget of hours): the
// CLI stops at the next forward run, writes the report of the best point so
// far marked incomplete, and exits with 130.
TEST_F(Fitter, CliInterruptWritesAnIncompleteReportAndExits130) {
  const std::string path = write_config(
      "interrupt", base_config(json::array({{{"method", "GN_DIRECT_L"}, {"max_evaluations", 100000}, {"tolerance", 1e-15}}})));
  const fs::path folder = dir_ / "interrupt";
  test::Child child({"fit", path, "-q"}, folder / "stdout.txt", folder / "stderr.txt");
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  ASSERT_TRUE(child.running()) << "the fit ended before the interrupt: " << slurp(folder / "stderr.txt");
  child.send(SIGINT);
  const std::optional<test::ChildExit> ended = child.wait_for(std::chrono::seconds(60));
  ASSERT_TRUE(ended) << "sootfit fit did not stop within 60 s of SIGINT";
  ASSERT_EQ(ended->signal, 0) << "killed by signal " << ended->signal;
  EXPECT_EQ(ended->exit_code, 130) << slurp(folder / "stderr.txt");

  ASSERT_TRUE(fs::exists(folder / "report.json"));
  const json report = json::parse(slurp(folder / "report.json"));  // throws (fails) if it does not parse
  EXPECT_EQ(report.at("statistics").at("complete"), false);
  EXPECT_TRUE(contains(report.at("statistics").at("termination").get<std::string>(), "interrupted"));
  EXPECT_GT(report.at("statistics").at("n_evaluations").get<long>(), 1);
  EXPECT_TRUE(report.at("parameters").contains("hamaker.tip.A_J"));
  ASSERT_TRUE(fs::exists(folder / "report.md"));
  EXPECT_TRUE(contains(slurp(folder / "report.md"), "INCOMPLETE")) << slurp(folder / "report.md");
}

// ---- features and the noise estimate.

// A hand-made sawtooth on a 1 nm axis, threshold 0.1 nN, forces in nN:
//   x:  0    1    2     3    4     5    6    7    8    9    10   11    12   13  14
//   f: 0.2  0.0 -0.25 -0.5 -0.75 -1.0 -0.7 -0.4 -0.6 -0.8 -0.3 -0.45 -0.6 0.0 0.0
// Three rises from pulling minima: -1.0 -> -0.4 over two samples (0.6, the
// full rise, not its first step), -0.8 -> -0.3 (0.5), -0.6 -> 0.0 (0.6);
// mean drop 1.7/3 nN. Max pull 1.0 nN, max compression 0.2 nN. Work of
// detachment: trapezoids of max(-f, 0) with dx = 1 nm; the pull is zero at
// both ends, so it is dx times the sum of the interior pulls
// 0 + 0.25 + 0.5 + 0.75 + 1.0 + 0.7 + 0.4 + 0.6 + 0.8 + 0.3 + 0.45 + 0.6 + 0 = 6.35 nN,
// i.e. 6.35e-18 J. Detachment distance: from the first pulling point
// (x = 2 nm) to the last one beyond the threshold (x = 12 nm): 10 nm.
struct Sawtooth {
  std::vector<double> axis, force_N;
};

Sawtooth hand_made_sawtooth(double axis_step) {
  const std::vector<double> nN = {0.2, 0.0, -0.25, -0.5, -0.75, -1.0, -0.7, -0.4, -0.6, -0.8, -0.3, -0.45, -0.6, 0.0, 0.0};
  Sawtooth s;
  for (std::size_t i = 0; i < nN.size(); ++i) {
    s.axis.push_back(axis_step * static_cast<double>(i));
    s.force_N.push_back(1e-9 * nN[i]);
  }
  return s;
}

TEST_F(Fitter, FeaturesOfAHandMadeSawtooth) {
  const Sawtooth s = hand_made_sawtooth(1e-9);
  const std::map<std::string, double> features =
      fit::curve_features(s.axis, s.force_N, 0.1e-9, fit::AxisMapping::Displacement);
  EXPECT_EQ(features.size(), fit::feature_names(fit::AxisMapping::Displacement).size());
  for (const std::string& name : fit::feature_names(fit::AxisMapping::Displacement)) {
    EXPECT_TRUE(features.count(name)) << name;
  }
  EXPECT_EQ(features.at("rupture_count"), 3.0);
  EXPECT_NEAR(features.at("mean_rupture_drop_N"), 1.7e-9 / 3.0, 1e-21);
  EXPECT_NEAR(features.at("max_pull_force_N"), 1.0e-9, 1e-21);
  EXPECT_NEAR(features.at("max_compression_force_N"), 0.2e-9, 1e-21);
  EXPECT_NEAR(features.at("work_of_detachment_J"), 6.35e-18, 1e-30);
  EXPECT_NEAR(features.at("detachment_distance_m"), 10e-9, 1e-21);
}

// The marks fit.png draws on the same sawtooth: the ruptures rise from the
// minima at indices 5 (-1.0 nN, to -0.4 at 7), 9 (-0.8, to -0.3 at 10) and
// 12 (-0.6, to 0 at 13 and on the flat to 14); the strongest pull is at 5; the detachment runs from
// the first pulling point (2) to the last beyond the threshold (12).
TEST_F(Fitter, FeatureMarksOfAHandMadeSawtooth) {
  const fit::FeatureMarks m = fit::feature_marks(hand_made_sawtooth(1e-9).force_N, 0.1e-9);
  ASSERT_EQ(m.ruptures.size(), 3u);
  const std::size_t lows[] = {5, 9, 12}, tops[] = {7, 10, 14};
  for (std::size_t r = 0; r < 3; ++r) {
    EXPECT_EQ(m.ruptures[r].low, lows[r]) << r;
    EXPECT_EQ(m.ruptures[r].top, tops[r]) << r;
  }
  EXPECT_EQ(m.max_pull, 5u);
  EXPECT_TRUE(m.pulls);
  EXPECT_EQ(m.detachment_first, 2u);
  EXPECT_EQ(m.detachment_last, 12u);
}

// Noise does not split a rupture: a pull to -1 nN, a rise over 40 samples to
// -0.2 nN, a pull to -0.9 nN and a rise over 40 samples to 0 has two
// ruptures of 0.8 and 0.9 nN. With +-0.02 nN of alternating noise on every
// sample (the rise is 0.02 nN per sample, so every other sample dips), the
// threshold of 0.1 nN still sees two, each within the noise of its size
// (stopping each climb at its first dip counted 18 ruptures).
TEST_F(Fitter, NoiseSmallerThanTheThresholdDoesNotSplitARupture) {
  std::vector<double> clean;
  const auto ramp = [&](double from, double to, int samples) {
    for (int k = 1; k <= samples; ++k) clean.push_back(from + (to - from) * k / samples);
  };
  clean.push_back(0.0);
  ramp(0.0, -1e-9, 49);
  ramp(-1e-9, -0.2e-9, 40);
  ramp(-0.2e-9, -0.9e-9, 40);
  ramp(-0.9e-9, 0.0, 40);
  std::vector<double> noisy = clean, axis;
  for (std::size_t i = 0; i < noisy.size(); ++i) {
    noisy[i] += (i % 2 ? 0.02e-9 : -0.02e-9);
    axis.push_back(1e-9 * static_cast<double>(i));
  }
  for (const std::vector<double>* f : {&clean, &noisy}) {
    const auto features = fit::curve_features(axis, *f, 0.1e-9, fit::AxisMapping::Displacement);
    EXPECT_EQ(features.at("rupture_count"), 2.0);
    EXPECT_NEAR(features.at("max_rupture_drop_N"), 0.9e-9, 0.041e-9);
    EXPECT_NEAR(features.at("mean_rupture_drop_N"), 0.85e-9, 0.041e-9);
  }
}

// The same sawtooth sampled every 1 ns on a time axis: the same computation,
// so the same numbers, but the integral of the pull over time is an impulse
// (6.35e-18 N s) and the span a duration (10 ns), and the names say so; the
// displacement names are absent.
TEST_F(Fitter, FeaturesOnATimeAxisAreNamedInTimeUnits) {
  const Sawtooth s = hand_made_sawtooth(1e-9);
  const std::map<std::string, double> features = fit::curve_features(s.axis, s.force_N, 0.1e-9, fit::AxisMapping::Time);
  EXPECT_EQ(features.size(), fit::feature_names(fit::AxisMapping::Time).size());
  for (const std::string& name : fit::feature_names(fit::AxisMapping::Time)) EXPECT_TRUE(features.count(name)) << name;
  EXPECT_NEAR(features.at("impulse_of_detachment_N_s"), 6.35e-18, 1e-30);
  EXPECT_NEAR(features.at("detachment_duration_s"), 10e-9, 1e-21);
  EXPECT_EQ(features.at("rupture_count"), 3.0);
  EXPECT_EQ(features.count("work_of_detachment_J"), 0u);
  EXPECT_EQ(features.count("detachment_distance_m"), 0u);

  EXPECT_EQ(fit::feature_name_on(fit::AxisMapping::Time, "work_of_detachment_J"), "impulse_of_detachment_N_s");
  EXPECT_EQ(fit::feature_name_on(fit::AxisMapping::Displacement, "detachment_duration_s"), "detachment_distance_m");
  EXPECT_EQ(fit::feature_name_on(fit::AxisMapping::Time, "max_pull_force_N"), "max_pull_force_N");
  EXPECT_EQ(fit::feature_name_on(fit::AxisMapping::Time, "pull_off_force_N"), "");
}

// Default scales: 10 % and 5 % of the measured value, with floors in the
// feature's unit: 1e-21 J and 1 nm on a displacement axis, 1e-21 N s and
// 1e-10 s on a time axis (why: features.cpp).
TEST_F(Fitter, DefaultFeatureScalesHaveFloorsInTheFeaturesUnits) {
  EXPECT_EQ(fit::default_feature_sigma("work_of_detachment_J", 0.0, kNoise), 1e-21);
  EXPECT_EQ(fit::default_feature_sigma("detachment_distance_m", 0.0, kNoise), 1e-9);
  EXPECT_EQ(fit::default_feature_sigma("impulse_of_detachment_N_s", 0.0, kNoise), 1e-21);
  EXPECT_EQ(fit::default_feature_sigma("detachment_duration_s", 0.0, kNoise), 1e-10);
  EXPECT_DOUBLE_EQ(fit::default_feature_sigma("impulse_of_detachment_N_s", 3e-18, kNoise), 3e-19);
  EXPECT_DOUBLE_EQ(fit::default_feature_sigma("detachment_duration_s", 2e-8, kNoise), 1e-9);
}

// The force features: 5 % (peaks) and 10 % (rupture drops) of the measured
// value, but never below twice the noise level (kNoise = 1e-11 N); a rupture
// count is known to one rupture.
TEST_F(Fitter, DefaultForceFeatureScalesStayAboveTheNoise) {
  EXPECT_DOUBLE_EQ(fit::default_feature_sigma("max_pull_force_N", 1e-9, kNoise), 5e-11);
  EXPECT_DOUBLE_EQ(fit::default_feature_sigma("max_compression_force_N", 1e-10, kNoise), 2e-11);
  EXPECT_DOUBLE_EQ(fit::default_feature_sigma("mean_rupture_drop_N", 3e-10, kNoise), 3e-11);
  EXPECT_DOUBLE_EQ(fit::default_feature_sigma("mean_rupture_drop_N", 1e-10, kNoise), 2e-11);
  EXPECT_EQ(fit::default_feature_sigma("rupture_count", 12.0, kNoise), 1.0);
  EXPECT_THROW(fit::default_feature_sigma("pull_off_force_N", 1.0, kNoise), std::invalid_argument);
}

// White noise of sigma 1e-11 N on a smooth ramp with five large steps (0.3 nN
// each, 30 sigma): the ramp only shifts the point differences by a constant
// (removed by the median) and the steps are five outliers among 3999
// differences, so 1.4826 MAD / sqrt 2 must return sigma within 10 % (the
// estimator's own scatter for 4000 points is about 2 %).
TEST_F(Fitter, EstimateNoiseIgnoresRampAndSteps) {
  Random rng(11);
  std::vector<double> f;
  double step = 0.0;
  for (int i = 0; i < 4000; ++i) {
    if (i == 500 || i == 1200 || i == 2000 || i == 2700 || i == 3500) step += 0.3e-9;
    f.push_back(-1e-9 + 2e-13 * i + step + kNoise * rng.normal());
  }
  EXPECT_NEAR(fit::estimate_noise(f), kNoise, 0.1 * kNoise);
}

// ---- hardening (issue 17): refusals and warnings of the fit itself.

// The message of an InputError from making the forward model (the checks that
// need the curves read), or "" with a failure when there is none.
std::string model_error(const std::string& path) {
  const fit::FitConfig config = fit::read_fit_config(path);
  try {
    const fit::ForwardModel model(config);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "the forward model of " << path << " was made without an error";
  return "";
}

// A SIGINT during the covariance runs after the last stage (here: the stop
// flag set as soon as the stage reports its end) cuts those runs short. The
// result must be incomplete and say so; it must not be complete with null
// standard errors and "not identifiable" verdicts drawn from failed runs.
TEST_F(Fitter, StopDuringTheCovarianceRunsGivesAnIncompleteResult) {
  const fit::FitConfig config = fit::read_fit_config(
      write_config("stop_in_covariance", base_config(json::array({{{"method", "LN_BOBYQA"}, {"max_evaluations", 3}}}))));
  ASSERT_TRUE(config.covariance);
  std::atomic<bool> stop{false};
  fit::FitOptions options;
  options.stop = &stop;
  options.log = [&](const std::string& line) {
    if (line.rfind("LN_BOBYQA:", 0) == 0) stop = true;  // the stage is done: the covariance runs come next
  };
  const fit::FitResult r = fit::run_fit(config, options);
  EXPECT_FALSE(r.statistics.complete) << r.statistics.termination;
  EXPECT_TRUE(contains(r.statistics.termination, "covariance: interrupted")) << r.statistics.termination;
  for (const std::string& w : r.warnings) EXPECT_FALSE(contains(w, "not identifiable")) << w;
  for (const fit::ParameterResult& p : r.parameters) {
    EXPECT_TRUE(p.identifiable) << p.name << ": no verdict can be drawn from interrupted runs";
    EXPECT_TRUE(std::isnan(p.stderr_)) << p.name;
  }
}

// An NLopt stage that steps to a value the scene refuses (a negative friction
// coefficient) stops with the scene's error naming the key, as a Ceres stage
// does: exit code 2, the message on stderr, and no report (NLopt used to turn
// the exception into "nlopt failure", exit code 1).
TEST_F(Fitter, NloptStageSteppingToARefusedValueExitsWith2NamingTheKey) {
  for (const std::string method : {"LN_BOBYQA", "ceres"}) {
    SCOPED_TRACE(method);
    json config = base_config(json::array({{{"method", method}, {"max_evaluations", 20}}}));
    config["parameters"] = {{"contact.sliding.mu", {{"initial", 0.0}, {"lower", -1.0}, {"upper", 1.0}, {"scale", "linear"}}}};
    config["optimizer"]["threads"] = 1;
    const std::string name = "refused_step_" + method;
    const std::string path = write_config(name, config);
    const RunResult r = run_sootfit({"fit", path, "-q"}, dir_ / name);
    ASSERT_GE(r.exit_code, 0) << "killed by a signal";
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_TRUE(contains(r.err, "key 'contact.sliding.mu'")) << r.err;
    EXPECT_FALSE(contains(r.err, "nlopt failure")) << r.err;
    EXPECT_FALSE(fs::exists(dir_ / name / "report.json")) << "a refused fit writes no report";
  }
}

// Measured times 1000 times longer than the run (time_scale 1000: the model's
// axis is divided by it): the fit goes on, and the report warns.
TEST_F(Fitter, CurveMostlyOutsideTheSimulatedRunIsWarned) {
  json config = base_config(json::array({{{"method", "LN_BOBYQA"}, {"max_evaluations", 1}}}));
  config["curves"][0]["time_scale"] = 1000.0;
  config["optimizer"]["covariance"] = false;
  const fit::FitResult r = fit("outside_axis", config);
  bool warned = false;
  for (const std::string& w : r.warnings) warned = warned || contains(w, "outside the simulated run");
  EXPECT_TRUE(warned) << "no warning among " << json(r.warnings).dump(1);
}

// One feature for two parameters: the fit would be underdetermined.
TEST_F(Fitter, RejectsFewerResidualsThanParameters) {
  json config = base_config(json::array({{{"method", "ceres"}}}));
  config["residual"] = {{"kind", "features"}, {"features", {"impulse_of_detachment_N_s"}}};
  const std::string message = model_error(write_config("too_few_residuals", config));
  EXPECT_TRUE(contains(message, "key 'parameters'")) << message;
  EXPECT_TRUE(contains(message, "2 parameters are fitted to 1 features")) << message;
}

// A curve of one point (one row of data) cannot be fitted.
TEST_F(Fitter, RejectsAOnePointCurve) {
  const fs::path curve = dir_ / "one_point.csv";
  std::ofstream(curve) << "time_s,force_N\n1e-9,-1e-10\n";
  json config = base_config(json::array({{{"method", "ceres"}}}));
  config["curves"][0]["file"] = curve.string();
  config["parameters"].erase("hamaker.tip.A_J");
  const std::string message = model_error(write_config("one_point", config));
  EXPECT_TRUE(contains(message, curve.string())) << message;
  EXPECT_TRUE(contains(message, "1 point: expected at least 2")) << message;
}

// noise_N = 1e-300 N: (1e-9 N / 1e-300 N)^2 overflows, and chi-square with it.
TEST_F(Fitter, RejectsANoiseLevelThatOverflowsTheChiSquare) {
  json config = base_config(json::array({{{"method", "ceres"}}}));
  config["curves"][0]["noise_N"] = 1e-300;
  const std::string message = model_error(write_config("tiny_noise", config));
  EXPECT_TRUE(contains(message, "key 'curves.0.noise_N'")) << message;
  EXPECT_TRUE(contains(message, "1e-300 N")) << message;
  EXPECT_TRUE(contains(message, "overflows")) << message;
}

// A key given twice: JSON leaves open which one counts, so neither does.
TEST_F(Fitter, RejectsADuplicateKeyNamingItsLine) {
  const fs::path folder = dir_ / "duplicate_key";
  fs::create_directories(folder);
  const std::string text = base_config(json::array({{{"method", "ceres"}}})).dump(2);
  const std::string doubled = std::string(text).insert(text.find("\"residual\""), "\"residual\": {},\n  ");
  const fs::path path = folder / "fit.json";
  std::ofstream(path) << doubled;
  try {
    fit::read_fit_config(path.string());
    ADD_FAILURE() << "a duplicate key was accepted";
  } catch (const InputError& e) {
    const std::string message = e.what();
    const int line = 1 + static_cast<int>(std::count(doubled.begin(), doubled.begin() + static_cast<std::ptrdiff_t>(doubled.rfind("\"residual\"")), '\n'));
    EXPECT_TRUE(contains(message, path.string() + ": line " + std::to_string(line) + ":")) << message;
    EXPECT_TRUE(contains(message, "\"residual\" appears twice")) << message;
  }
}

// A missing scene names the configuration and its key, not only the scene;
// a folder where a file should be is called a folder.
TEST_F(Fitter, RejectsAMissingSceneOrAFolderForAFileNamingTheKey) {
  json config = base_config(json::array({{{"method", "ceres"}}}));
  config["scene"] = "no_such_scene.json";
  std::string message = config_error("missing_scene", config);
  EXPECT_TRUE(contains(message, (dir_ / "missing_scene" / "fit.json").string() + ": key 'scene'")) << message;
  EXPECT_TRUE(contains(message, "no such scene file")) << message;

  config = base_config(json::array({{{"method", "ceres"}}}));
  config["scene"] = ".";
  message = config_error("folder_scene", config);
  EXPECT_TRUE(contains(message, "key 'scene'") && contains(message, "is a directory")) << message;

  config = base_config(json::array({{{"method", "ceres"}}}));
  config["curves"][0]["file"] = ".";
  message = config_error("folder_curve", config);
  EXPECT_TRUE(contains(message, "key 'curves.0.file'") && contains(message, "is a directory")) << message;
}

}  // namespace
