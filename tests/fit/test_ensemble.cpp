// Ensemble fits (suite `Ensemble`): the Gaussian feature likelihood on known
// member sets, the new features on a hand-made sawtooth, the probe choice,
// bad ensemble blocks, and ensemble fits of the one-particle pull-off scene
// (data/scenes/single_particle_pull.json shortened as in test_fitter.cpp,
// about 20 ms per run) against the shipped demo curve, with members that are
// the same particle at slightly different heights above the substrate.
#include <cmath>
#include <limits>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sootfit/core/errors.hpp"
#include "sootfit/fit/ensemble.hpp"
#include "sootfit/fit/features.hpp"
#include "sootfit/fit/fit_config.hpp"
#include "sootfit/fit/fitter.hpp"
#include "sootfit/fit/forward_model.hpp"
#include "sootfit/fit/likelihood.hpp"
#include "sootfit/fit/objective.hpp"
#include "sootfit/fit/optimizers.hpp"
#include "../support/scratch.hpp"
#include "../support/subprocess.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace sootfit;

const std::string kSource = SOOTFIT_SOURCE_DIR;
const std::string kScene = kSource + "/data/scenes/single_particle_pull.json";
const std::string kCurve = kSource + "/data/curves/demo_single_particle_pull.csv";
const std::string kParticle = kSource + "/data/aggregates/single_particle.xyz";
constexpr double kRadius = 1.4e-8;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// One feature, two members at 0 and 2 (in units of the scale): mean 1, sample
// variance 2; lambda = min(1, 1/2) leaves a 1x1 matrix unchanged, and
// Sigma = 1 + (1 + 1/2) 2 = 4, so ln det = ln 4 and for y = 3 the whitened
// residual is (1 - 3) / 2 = -1.
TEST(EnsembleLikelihood, OneFeatureTwoMembers) {
  Eigen::MatrixXd f(2, 1);
  f << 0.0, 2.0;
  const fit::EnsembleGaussian g = fit::ensemble_gaussian(f);
  EXPECT_DOUBLE_EQ(g.mean[0], 1.0);
  EXPECT_DOUBLE_EQ(g.geometric(0, 0), 3.0);
  EXPECT_DOUBLE_EQ(g.covariance(0, 0), 4.0);
  EXPECT_DOUBLE_EQ(g.log_det, std::log(4.0));
  EXPECT_DOUBLE_EQ(fit::whitened_residual(g, g.mean, Eigen::VectorXd::Constant(1, 3.0))[0], -1.0);
}

// Two features, four members on the diagonal (0,0), (1,1), (2,2), (3,3):
// sample variances and covariance 5/3. lambda = min(1, 2/4) = 1/2 halves the
// covariance to 5/6, the factor 1 + 1/4 gives geometric [[25/12, 25/24],
// [25/24, 25/12]], Sigma = I + that, det = (37/12)^2 - (25/24)^2 = 4851/576.
// The cost r^T r + ln det Sigma is -2 ln N(y; mu, Sigma) - d ln 2 pi, here
// checked against the explicit inverse.
TEST(EnsembleLikelihood, ShrinkageLogDetAndTheGaussianOfTwoFeatures) {
  Eigen::MatrixXd f(4, 2);
  f << 0, 0, 1, 1, 2, 2, 3, 3;
  const fit::EnsembleGaussian g = fit::ensemble_gaussian(f);
  EXPECT_DOUBLE_EQ(fit::shrinkage_weight(4, 2), 0.5);
  EXPECT_NEAR(g.geometric(0, 0), 25.0 / 12.0, 1e-14);
  EXPECT_NEAR(g.geometric(0, 1), 25.0 / 24.0, 1e-14);
  EXPECT_NEAR(g.log_det, std::log(4851.0 / 576.0), 1e-13);
  const Eigen::Vector2d y(0.5, 3.0);
  const Eigen::VectorXd r = fit::whitened_residual(g, g.mean, y);
  const Eigen::Vector2d d = g.mean - y;
  const double quadratic = d.dot(g.covariance.inverse() * d);
  EXPECT_NEAR(r.squaredNorm(), quadratic, 1e-12);
  const double minus_two_log_density =
      quadratic + std::log(g.covariance.determinant()) + 2.0 * std::log(2.0 * M_PI);
  EXPECT_NEAR(r.squaredNorm() + g.log_det + 2.0 * std::log(2.0 * M_PI), minus_two_log_density, 1e-12);
}

// Fewer members than features: lambda = 1 keeps the variances only (the
// floor), so Sigma is diagonal however the members correlate.
TEST(EnsembleLikelihood, FewMembersKeepOnlyTheVariances) {
  Eigen::MatrixXd f(2, 3);
  f << 0, 0, 0, 1, 2, 3;
  const fit::EnsembleGaussian g = fit::ensemble_gaussian(f);
  EXPECT_DOUBLE_EQ(fit::shrinkage_weight(2, 3), 1.0);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (i != j) EXPECT_EQ(g.covariance(i, j), 0.0) << i << "," << j;
  // Variances 0.5, 2, 4.5, times 1.5, plus 1.
  EXPECT_DOUBLE_EQ(g.covariance(2, 2), 1.0 + 1.5 * 4.5);
}

// Three curves of one sample against four members with one feature at 0, 1,
// 2, 3 (mean mu = 1.5, sample variance s = 5/3), measured y = 0.5, 2, 4. The
// curves' geometric draws are independent, Sigma = 1 + s each, but they share
// the error of the 4-member mean, D = s/4. The joint Gaussian then factors
// (Helmert) into the scatter about the measured mean ybar and the mean's
// misfit: sum (y_j - ybar)^2 / Sigma + 2 ln Sigma + 3 (ybar - mu)^2 /
// (Sigma + 3 D) + ln(Sigma + 3 D) = 5.97982... Treating the curves as
// independent, each with 1 + (1 + 1/4) s, would give 5.81047.
TEST(EnsembleLikelihood, CurvesOfOneSampleShareTheErrorOfTheEnsembleMean) {
  Eigen::MatrixXd f(4, 3);
  for (int m = 0; m < 4; ++m) f.row(m).setConstant(m);
  const fit::FeatureColumns columns{{0, 1, 2}, {"max_pull_force_N", "max_pull_force_N", "max_pull_force_N"}};
  const fit::EnsembleGaussian g = fit::ensemble_gaussian(f, columns);
  const Eigen::Vector3d y(0.5, 2.0, 4.0);
  const double s = 5.0 / 3.0, sigma = 1.0 + s, shared = s / 4.0, ybar = 6.5 / 3.0;
  const double helmert = ((0.5 - ybar) * (0.5 - ybar) + (2.0 - ybar) * (2.0 - ybar) + (4.0 - ybar) * (4.0 - ybar)) / sigma +
                         2.0 * std::log(sigma) + 3.0 * (ybar - 1.5) * (ybar - 1.5) / (sigma + 3.0 * shared) +
                         std::log(sigma + 3.0 * shared);
  EXPECT_NEAR(helmert, 5.979824989860404, 1e-12);
  const Eigen::VectorXd r = fit::whitened_residual(g, g.mean, y);
  EXPECT_NEAR(r.squaredNorm() + g.log_det, helmert, 1e-12);
  EXPECT_NEAR(g.covariance(0, 1), shared, 1e-14);
  EXPECT_NEAR(g.covariance(0, 0), 1.0 + 1.25 * s, 1e-14);
}

// Two curves with two features each: between different features the
// covariance is shrunk by 1 - lambda as within one curve, also across curves
// (lambda = min(1, 2/4) = 1/2 with 4 members), while one feature's covariance
// across the two curves is kept whole. Members on the diagonal: every sample
// covariance is 5/3.
TEST(EnsembleLikelihood, AcrossCurvesOnlyCovariancesOfDifferentFeaturesAreShrunk) {
  Eigen::MatrixXd f(4, 4);
  for (int m = 0; m < 4; ++m) f.row(m).setConstant(m);
  const fit::FeatureColumns columns{{0, 0, 1, 1}, {"a", "b", "a", "b"}};
  const fit::EnsembleGaussian g = fit::ensemble_gaussian(f, columns);
  const double s = 5.0 / 3.0;
  EXPECT_NEAR(g.geometric(0, 1), 1.25 * 0.5 * s, 1e-14);  // curve 0: a with b
  EXPECT_NEAR(g.geometric(0, 2), 0.25 * s, 1e-14);        // a in curve 0 with a in curve 1
  EXPECT_NEAR(g.geometric(0, 3), 0.25 * 0.5 * s, 1e-14);  // a in curve 0 with b in curve 1
  // One curve alone is the one-curve formula, bit for bit.
  const fit::EnsembleGaussian one = fit::ensemble_gaussian(f.leftCols(2));
  const fit::EnsembleGaussian labelled = fit::ensemble_gaussian(f.leftCols(2), fit::FeatureColumns{{0, 0}, {"a", "b"}});
  EXPECT_EQ(one.covariance, labelled.covariance);
}

// The moments likelihood, one feature: curves at 1, 2, 3, 4 (in units of the
// scale) have mean 2.5 and sample variance 5/3 (above the measurement
// variance 1, so no floor); with M = 5 members the mean's covariance is
// (1/4 + 1/5) 5/3 = 0.75, and a members' mean of 3 gives r = 0.5 / sqrt(0.75)
// and ln det = ln 0.75.
// Two features, curves (0,0), (2,2), (4,4), (0,6): variances 11/3 and 20/3,
// covariance 2/3; lambda = min(1, 2/4) halves the covariance; with M = 4 the
// factor is 1/4 + 1/4: Sigma_D = [[11/6, 1/6], [1/6, 10/3]].
// Curves that all agree have no scatter: each variance is floored at the
// measurement variance (here 2), Sigma_D = (1/3 + 1/2) 2 = 5/3.
TEST(EnsembleLikelihood, MomentsCompareTheMeasuredMeanWithTheMembersMean) {
  Eigen::MatrixXd y(4, 1);
  y << 1, 2, 3, 4;
  fit::EnsembleGaussian g = fit::moments_gaussian(y, 5, Eigen::VectorXd::Ones(1));
  EXPECT_DOUBLE_EQ(g.mean[0], 2.5);
  EXPECT_NEAR(g.covariance(0, 0), 0.75, 1e-15);
  EXPECT_NEAR(fit::whitened_residual(g, Eigen::VectorXd::Constant(1, 3.0), g.mean)[0], 0.5 / std::sqrt(0.75), 1e-15);
  EXPECT_NEAR(g.log_det, std::log(0.75), 1e-15);

  Eigen::MatrixXd y2(4, 2);
  y2 << 0, 0, 2, 2, 4, 4, 0, 6;
  g = fit::moments_gaussian(y2, 4, Eigen::VectorXd::Ones(2));
  EXPECT_NEAR(g.covariance(0, 0), 11.0 / 6.0, 1e-14);
  EXPECT_NEAR(g.covariance(1, 1), 10.0 / 3.0, 1e-14);
  EXPECT_NEAR(g.covariance(0, 1), 1.0 / 6.0, 1e-14);
  EXPECT_NEAR(g.covariance(1, 0), 1.0 / 6.0, 1e-14);

  Eigen::MatrixXd same(3, 1);
  same << 7, 7, 7;
  g = fit::moments_gaussian(same, 2, Eigen::VectorXd::Constant(1, 2.0));
  EXPECT_NEAR(g.covariance(0, 0), 5.0 / 3.0, 1e-15);
}

// The sawtooth of test_fitter.cpp (three ruptures of 0.6, 0.5 and 0.6 nN
// over a 14 nm axis): sorted drops 0.5, 0.6, 0.6 nN, so q10 = 0.5 + 0.2 x 0.1
// = 0.52 nN, q50 = q90 = max = 0.6 nN, and 3 ruptures / 0.014 um = 214.29 per um.
TEST(EnsembleFeatures, DropQuantilesLargestDropAndRuptureDensity) {
  const std::vector<double> nN = {0.2, 0.0, -0.25, -0.5, -0.75, -1.0, -0.7, -0.4, -0.6, -0.8, -0.3, -0.45, -0.6, 0.0, 0.0};
  std::vector<double> x, f;
  for (std::size_t i = 0; i < nN.size(); ++i) {
    x.push_back(1e-9 * static_cast<double>(i));
    f.push_back(1e-9 * nN[i]);
  }
  const auto features = fit::curve_features(x, f, 0.1e-9, fit::AxisMapping::Displacement);
  EXPECT_NEAR(features.at("rupture_drop_q10_N"), 0.52e-9, 1e-21);
  EXPECT_NEAR(features.at("rupture_drop_q50_N"), 0.6e-9, 1e-21);
  EXPECT_NEAR(features.at("rupture_drop_q90_N"), 0.6e-9, 1e-21);
  EXPECT_NEAR(features.at("max_rupture_drop_N"), 0.6e-9, 1e-21);
  EXPECT_NEAR(features.at("ruptures_per_um"), 3.0 / 0.014, 1e-9);
  const auto on_time = fit::curve_features(x, f, 0.1e-9, fit::AxisMapping::Time);
  EXPECT_NEAR(on_time.at("ruptures_per_us"), 3.0 / 0.014, 1e-9) << "per microsecond of a 14 ns axis";
  EXPECT_EQ(on_time.count("ruptures_per_um"), 0u);
  EXPECT_EQ(fit::quantile({}, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(fit::quantile({4.0, 1.0, 2.0, 3.0}, 0.5), 2.5);
}

// Centres at z = 0, 5, 3, 4.5 and 4 (R = 1; x = 0, 10, 20, 30 and 30.5): the
// highest is 1; within 2R of the top (z >= 3) are 1, 2, 3 and 4, but 4 lies
// below 3 within 2R in x-y (covered, the tip cannot reach it), so random_top
// picks one of 1, 2 and 3, the same for the same seed; index 7 is outside
// the 5 particles and the error names the key.
TEST(EnsembleProbe, HighestRandomTopAndIndex) {
  const std::vector<Eigen::Vector3d> z = {{0, 0, 0}, {10, 0, 5}, {20, 0, 3}, {30, 0, 4.5}, {30.5, 0, 4}};
  fit::ProbeSpec highest;
  EXPECT_EQ(fit::resolve_probe(highest, z, 1.0, 1, "f.json", "m"), 1);
  fit::ProbeSpec top{fit::ProbeSpec::Kind::RandomTop, 0, "ensemble.probe"};
  std::set<int> picked;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    const int p = fit::resolve_probe(top, z, 1.0, seed, "f.json", "m");
    EXPECT_EQ(p, fit::resolve_probe(top, z, 1.0, seed, "f.json", "m"));
    picked.insert(p);
  }
  EXPECT_EQ(picked, (std::set<int>{1, 2, 3}));
  fit::ProbeSpec index{fit::ProbeSpec::Kind::Index, 7, "ensemble.members.0.probe"};
  try {
    fit::resolve_probe(index, z, 1.0, 1, "f.json", "m");
    ADD_FAILURE() << "index 7 of 5 particles was accepted";
  } catch (const InputError& e) {
    EXPECT_TRUE(contains(e.what(), "ensemble.members.0.probe")) << e.what();
  }
}

class Ensemble : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_.emplace("ensemble");
    dir_ = scratch_->path();
    for (const auto& [name, z] : {std::pair{"p100.xyz", "1"}, std::pair{"p101.xyz", "1.01"}, std::pair{"p103.xyz", "1.03"}})
      std::ofstream(dir_ / name) << "x,y,z\n0,0," << z << "\n";
  }
  static void TearDownTestSuite() { scratch_.reset(); }

  static json member(const std::string& file) {
    return {{"aggregate", (dir_ / file).string()}, {"length_unit_m", kRadius}};
  }

  // A features fit of the two Hamaker constants to the demo curve.
  static json base_config(const json& ensemble) {
    json c = {
        {"scene", kScene},
        {"scene_overrides", {{"protocol.final_height_m", 4.3e-8}, {"protocol.dwell_s", 1e-9}}},
        {"curves", json::array({{{"file", kCurve}, {"axis", "time"}, {"noise_N", 1e-11}}})},
        {"residual", {{"kind", "features"}, {"features", {"max_pull_force_N", "impulse_of_detachment_N_s"}}}},
        {"parameters",
         {{"hamaker.substrate.A_J", {{"initial", 2e-19}, {"lower", 1e-20}, {"upper", 2e-18}}},
          {"hamaker.tip.A_J", {{"initial", 5e-19}, {"lower", 2e-19}, {"upper", 2e-17}}}}},
        {"optimizer", {{"pipeline", json::array({{{"method", "LN_BOBYQA"}, {"max_evaluations", 6}}})}, {"covariance", false}}},
    };
    if (!ensemble.is_null()) c["ensemble"] = ensemble;
    return c;
  }

  static std::string write_config(const std::string& name, const json& config) {
    const fs::path folder = dir_ / name;
    fs::create_directories(folder);
    std::ofstream(folder / "fit.json") << config.dump(2) << "\n";
    return (folder / "fit.json").string();
  }

  // The InputError message of reading `config` as <name>/fit.json ("no error" if it reads).
  static std::string message(const json& config, const std::string& name) {
    try {
      fit::read_fit_config(write_config(name, config));
    } catch (const InputError& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  }

  // The start point's evaluation.
  static fit::Evaluation start(const fit::FitConfig& config) {
    const fit::ForwardModel model(config);
    fit::Objective objective(model, 1, nullptr);
    return objective.evaluate(config.parameters.initial_scaled());
  }

  static std::optional<test::ScratchDir> scratch_;
  static fs::path dir_;
};

std::optional<test::ScratchDir> Ensemble::scratch_;
fs::path Ensemble::dir_;

// Two identical members have no geometric spread: Sigma_geo = 0, so Sigma =
// I (features in units of their scales), ln det Sigma = 0 exactly, and the
// whitened residuals are those of the plain feature fit of one of them (to
// rounding: the ensemble scales the model and the measured feature before
// subtracting, the plain residual after).
TEST_F(Ensemble, IdenticalMembersGiveThePlainFeatureResidual) {
  const json members = {{"members", {member("p100.xyz"), member("p100.xyz")}}};
  const fit::FitConfig ensemble = fit::read_fit_config(write_config("identical", base_config(members)));
  json plain = base_config(nullptr);
  plain["scene_overrides"]["aggregate.file"] = (dir_ / "p100.xyz").string();
  const fit::FitConfig single = fit::read_fit_config(write_config("single", plain));
  const fit::Evaluation e = start(ensemble), p = start(single);
  EXPECT_EQ(e.log_det, 0.0);
  ASSERT_EQ(e.residuals.size(), p.residuals.size());
  for (Eigen::Index i = 0; i < e.residuals.size(); ++i) EXPECT_NEAR(e.residuals[i], p.residuals[i], 1e-12) << i;
  EXPECT_NEAR(e.cost, p.cost, 1e-11);
}

// With residual.feature_transform "asinh" a feature f of scale s enters as
// asinh(f / s), with the measurement variance of that at the measured y,
// 1 / (1 + (y / s)^2). Two identical members leave Sigma = that diagonal, so
// ln det Sigma = -sum ln(1 + (y / s)^2), and the whitened residuals are the
// plain asinh fit's, (asinh(m / s) - asinh(y / s)) sqrt(1 + (y / s)^2),
// computed here from the untransformed residual (m - y) / s.
TEST_F(Ensemble, AsinhFeaturesUseTheMeasurementVarianceAtTheMeasuredValue) {
  const json members = {{"members", {member("p100.xyz"), member("p100.xyz")}}};
  json with_asinh = base_config(members);
  with_asinh["residual"]["feature_transform"] = "asinh";
  const fit::FitConfig ensemble = fit::read_fit_config(write_config("identical_asinh", with_asinh));
  json plain = base_config(nullptr);
  plain["scene_overrides"]["aggregate.file"] = (dir_ / "p100.xyz").string();
  const fit::FitConfig linear = fit::read_fit_config(write_config("single_linear", plain));
  plain["residual"]["feature_transform"] = "asinh";
  const fit::FitConfig single = fit::read_fit_config(write_config("single_asinh", plain));
  const fit::Evaluation e = start(ensemble), a = start(single), p = start(linear);
  const fit::ForwardModel model(single);
  const Eigen::VectorXd y = model.scaled_measured(0);  // asinh(y / s)
  double log_det = 0.0;
  ASSERT_EQ(e.residuals.size(), 2);
  for (Eigen::Index i = 0; i < 2; ++i) {
    const double ys = std::sinh(y[i]), ms = p.residuals[i] + ys;
    log_det -= std::log(1.0 + ys * ys);
    const double expected = (std::asinh(ms) - std::asinh(ys)) * std::sqrt(1.0 + ys * ys);
    EXPECT_NEAR(a.residuals[i], expected, 1e-9 * (1.0 + std::abs(expected))) << i;
    EXPECT_NEAR(e.residuals[i], expected, 1e-9 * (1.0 + std::abs(expected))) << i;
  }
  EXPECT_NEAR(e.log_det, log_det, 1e-12);
}

// feature_transform belongs to the features residual, and has two values.
TEST_F(Ensemble, FeatureTransformIsCheckedAtReading) {
  json pointwise = base_config(nullptr);
  pointwise["residual"] = {{"kind", "pointwise"}, {"feature_transform", "asinh"}};
  EXPECT_TRUE(contains(message(pointwise, "transform_pointwise"), "residual.feature_transform")) << message(pointwise, "transform_pointwise");
  json unknown = base_config(nullptr);
  unknown["residual"]["feature_transform"] = "log";
  const std::string m = message(unknown, "transform_unknown");
  EXPECT_TRUE(contains(m, "residual.feature_transform") && contains(m, "asinh")) << m;
}

// Members that differ: the cost is the whitened chi-square plus ln det Sigma,
// Sigma from the members' own features (recomputed here from the stored
// member features), and every member ran.
TEST_F(Ensemble, CostIsWhitenedChiSquarePlusLogDet) {
  const json members = {{"members", {member("p100.xyz"), member("p101.xyz"), member("p103.xyz")}}};
  const fit::FitConfig config = fit::read_fit_config(write_config("three", base_config(members)));
  const fit::ForwardModel model(config);
  fit::Objective objective(model, 1, nullptr);
  const fit::Evaluation e = objective.evaluate(config.parameters.initial_scaled());
  ASSERT_EQ(e.member_features.size(), 1u);
  ASSERT_EQ(e.member_features[0].rows(), 3);
  EXPECT_EQ(e.member_failed, std::vector<char>(3, 0));
  const fit::EnsembleGaussian g = fit::ensemble_gaussian(e.member_features[0]);
  EXPECT_GT(g.geometric(0, 0), 0.0) << "the heights change the pull-off force";
  EXPECT_DOUBLE_EQ(e.log_det, g.log_det);
  const Eigen::VectorXd r = fit::whitened_residual(g, g.mean, model.scaled_measured(0));
  EXPECT_DOUBLE_EQ(e.chi_square, r.squaredNorm());
  EXPECT_DOUBLE_EQ(e.cost, r.squaredNorm() + g.log_det);
}

// A member that became unstable (its row NaN, member_failed set) is left
// out: with min_members 2 the likelihood comes from the other two members
// alone; with min_members 3 the evaluation has too few and fails.
TEST_F(Ensemble, UnstableMemberIsLeftOutAboveTheMinimum) {
  json ensemble = {{"members", {member("p100.xyz"), member("p101.xyz"), member("p103.xyz")}}, {"min_members", 2}};
  const fit::FitConfig config = fit::read_fit_config(write_config("unstable", base_config(ensemble)));
  const fit::ForwardModel model(config);
  fit::Objective objective(model, 1, nullptr);
  fit::Evaluation e = objective.compute(config.parameters.initial_scaled());
  const Eigen::MatrixXd first_two = e.member_features[0].topRows(2);
  e.member_failed[2] = 1;
  e.member_features[0].row(2).setConstant(std::numeric_limits<double>::quiet_NaN());
  const fit::WhitenedResiduals w = objective.whiten(e);
  ASSERT_TRUE(w.enough);
  const fit::EnsembleGaussian g = fit::ensemble_gaussian(first_two);
  EXPECT_DOUBLE_EQ(w.log_det, g.log_det);
  const Eigen::VectorXd r = fit::whitened_residual(g, g.mean, model.scaled_measured(0));
  for (Eigen::Index i = 0; i < r.size(); ++i) EXPECT_DOUBLE_EQ(w.residuals[i], r[i]) << i;

  ensemble["min_members"] = 3;
  const fit::FitConfig strict = fit::read_fit_config(write_config("unstable_strict", base_config(ensemble)));
  const fit::ForwardModel strict_model(strict);
  const fit::Objective strict_objective(strict_model, 1, nullptr);
  EXPECT_FALSE(strict_objective.whiten(e).enough);
}

// A Ceres stage on an ensemble (Sigma held at each iteration's point) ends at
// a cost no higher than the start's, and its reported point is the lowest
// cost (chi-square + ln det Sigma) of the history.
TEST_F(Ensemble, CeresStageLowersTheNegativeLogLikelihood) {
  json config = base_config({{"members", {member("p100.xyz"), member("p101.xyz"), member("p103.xyz")}}});
  config["optimizer"] = {{"pipeline", json::array({{{"method", "ceres"}, {"max_iterations", 1}}})}, {"covariance", false}};
  const fit::FitConfig c = fit::read_fit_config(write_config("ceres", config));
  const fit::ForwardModel model(c);
  fit::Objective objective(model, 2, nullptr);
  const fit::Evaluation start = objective.evaluate(c.parameters.initial_scaled());
  fit::StageSpec stage;
  stage.method = "ceres";
  stage.max_iterations = 1;
  const fit::StageResult r = fit::run_ceres_stage(objective, stage, c.residual, start.scaled);
  EXPECT_GT(r.evaluations, 4) << "an iteration takes the 4 difference points and a trial step";
  EXPECT_LT(objective.best().cost, start.cost);
  for (const fit::Evaluation& e : objective.history()) EXPECT_GE(e.cost, objective.best().cost);
}

// An ensemble fit (an NLopt stage, then the covariance with Sigma held at
// the optimum) is bitwise the same on 1 and 2 threads, and counts members x
// evaluations forward runs.
TEST_F(Ensemble, ResultDoesNotDependOnThreadCount) {
  json config = base_config({{"members", {member("p100.xyz"), member("p101.xyz"), member("p103.xyz"), member("p101.xyz")}}});
  config["optimizer"] = {{"pipeline", json::array({{{"method", "LN_BOBYQA"}, {"max_evaluations", 2}}})}, {"covariance", true},
                         {"scale_covariance", false}};
  const fit::FitConfig c = fit::read_fit_config(write_config("threads", config));
  fit::FitOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const fit::FitResult a = fit::run_fit(c, one), b = fit::run_fit(c, two);
  ASSERT_EQ(a.parameters.size(), b.parameters.size());
  for (std::size_t k = 0; k < a.parameters.size(); ++k) {
    EXPECT_EQ(a.parameters[k].value, b.parameters[k].value) << a.parameters[k].name;
    EXPECT_EQ(a.parameters[k].stderr_, b.parameters[k].stderr_) << a.parameters[k].name;
  }
  EXPECT_EQ(a.history_chi_square, b.history_chi_square);
  EXPECT_EQ(a.statistics.n_forward_runs, 4 * a.statistics.n_evaluations);
  ASSERT_TRUE(a.ensemble.enabled);
  EXPECT_EQ(a.ensemble.members_m, 2);
  ASSERT_EQ(a.ensemble.member_count.size(), 2u);
  // The 2M column is the reported Wald interval itself.
  EXPECT_EQ(a.ensemble.member_count[0].lower_2m, a.parameters[0].ci95_lower);
  EXPECT_TRUE(std::isfinite(a.ensemble.member_count[0].lower_m));
  // The geometric spread enters the uncertainty: the total sd exceeds the measurement scale.
  ASSERT_FALSE(a.ensemble.features.empty());
  EXPECT_GT(a.ensemble.features[0].total_sd, a.ensemble.features[0].measurement_sd);
}

// `sootfit fit` writes the ensemble into every report file and ensemble.png.
TEST_F(Ensemble, ReportCarriesTheEnsemble) {
  const json members = {{"members", {member("p100.xyz"), member("p101.xyz"), member("p103.xyz")}}};
  const std::string path = write_config("report", base_config(members));
  const test::RunResult r = test::run_sootfit({"fit", path, "-q", "-j", "2"}, dir_ / "report");
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 4) << r.err;
  const json report = json::parse(test::slurp(dir_ / "report" / "report.json"));
  ASSERT_TRUE(report.contains("ensemble"));
  EXPECT_EQ(report["ensemble"]["members"].size(), 3u);
  EXPECT_EQ(report["ensemble"]["features"].size(), 2u);
  EXPECT_EQ(report["ensemble"]["features"][0]["members"].size(), 3u);
  EXPECT_EQ(report["statistics"]["n_forward_runs"], 3 * report["statistics"]["n_evaluations"].get<long>());
  EXPECT_TRUE(contains(test::slurp(dir_ / "report" / "report.md"), "## [[Ensemble]]"));
  EXPECT_TRUE(contains(test::slurp(dir_ / "report" / "report.h5"), "member_values"));
  EXPECT_TRUE(fs::exists(dir_ / "report" / "ensemble.png") || contains(test::slurp(dir_ / "report" / "report.md"), "ensemble.png was not written"));
}

// Bad ensemble blocks stop `sootfit fit` before any run with exit code 2 and
// one error naming the key.
TEST_F(Ensemble, BadBlocksNameTheKey) {
  const auto error_of = [&](const std::string& name, const json& ensemble) {
    const std::string path = write_config(name, base_config(ensemble));
    const test::RunResult r = test::run_sootfit({"fit", path, "-q"}, dir_ / name);
    EXPECT_EQ(r.exit_code, 2) << name << ": " << r.err;
    EXPECT_FALSE(fs::exists(dir_ / name / "report.json")) << name;
    return r.err;
  };
  json missing = member("p100.xyz");
  missing["aggregate"] = (dir_ / "no_such.xyz").string();
  EXPECT_TRUE(contains(error_of("missing", {{"members", {member("p100.xyz"), missing}}}), "ensemble.members.1.aggregate"));
  const json bad_df = {{"generate", {{"n", 10}, {"df", 3.5}, {"kf", 1.3}, {"seeds", {1, 2}}}}};
  EXPECT_TRUE(contains(error_of("df", bad_df), "ensemble.generate.df"));
  const json bad_kf = {{"generate", {{"n", 10}, {"df", 1.8}, {"kf", -1.0}, {"seeds", {1, 2}}}}};
  EXPECT_TRUE(contains(error_of("kf", bad_kf), "ensemble.generate.kf"));
  json far = member("p101.xyz");
  far["probe"] = 5;
  EXPECT_TRUE(contains(error_of("probe", {{"members", {member("p100.xyz"), far}}}), "ensemble.members.1.probe"));
  EXPECT_TRUE(contains(error_of("unknown", {{"members", {member("p100.xyz"), member("p101.xyz")}}, {"memebrs", 1}}),
                       "memebrs"));
}

// Generated members are made once into the fit's cache folder and reused
// while the recipe is unchanged (the files are not rewritten); another
// recipe gets another folder.
TEST_F(Ensemble, GeneratedMembersAreCachedByRecipe) {
  json ensemble = {{"generate", {{"n", 6}, {"df", 1.8}, {"kf", 1.3}, {"seeds", {4, 5}}}}};
  json with_room = base_config(ensemble);
  with_room["scene_overrides"]["protocol.final_height_m"] = 3e-7;  // above the taller aggregates
  const fit::FitConfig config = fit::read_fit_config(write_config("generated", with_room));
  const std::vector<fit::EnsembleMember> first = fit::build_ensemble(config, 1);
  ASSERT_EQ(first.size(), 2u);
  EXPECT_EQ(first[0].particles, 6u);
  const fs::path folder = fit::ensemble_cache_folder(config);
  const fs::path file = folder / "member_seed4.xyz";
  ASSERT_TRUE(fs::exists(file));
  const auto written = fs::last_write_time(file);
  const std::vector<fit::EnsembleMember> again = fit::build_ensemble(config, 1);
  EXPECT_EQ(fs::last_write_time(file), written);
  EXPECT_EQ(again[1].overrides, first[1].overrides);
  with_room["ensemble"]["generate"]["n"] = 7;
  const fit::FitConfig other = fit::read_fit_config(write_config("generated", with_room));
  EXPECT_NE(fit::ensemble_cache_folder(other), folder.string());
}

// A deposited recipe runs `sootfit deposit`'s code on the generated
// aggregate; one that cannot come to rest within max_time_s (here 20 steps
// of 5e-14 s) stops before any fit run with an error naming ensemble.deposit.
TEST_F(Ensemble, DepositThatDoesNotSettleNamesTheKey) {
  json config = base_config({{"generate", {{"n", 3}, {"seeds", {1, 2}}}},
                             {"deposit", {{"max_time_s", 1e-12}, {"rest_steps", 10}}}});
  config["scene_overrides"]["protocol.final_height_m"] = 3e-7;
  const fit::FitConfig c = fit::read_fit_config(write_config("deposit", config));
  try {
    fit::build_ensemble(c, 1);
    ADD_FAILURE() << "a deposition of 20 steps came to rest";
  } catch (const InputError& e) {
    EXPECT_TRUE(contains(e.what(), "ensemble.deposit")) << e.what();
    EXPECT_TRUE(contains(e.what(), "did not come to rest")) << e.what();
  }
}

// ensemble.likelihood "moments" on three copies of one curve (no scatter:
// each variance floored at the measurement variance 1) and three members:
// the first curve's block holds L^-1 (mu - y) with Sigma_D = (1/3 + 1/3) I,
// i.e. (mu - y) / sqrt(2/3) per feature, the other blocks are zero, ln det
// Sigma_D = 2 ln(2/3) for the two features, and the goodness of fit counts 2
// data, not 6. Fewer than 3 curves, curves modelled differently, or an
// unknown likelihood are refused naming ensemble.likelihood.
TEST_F(Ensemble, MomentsLikelihoodComparesTheMeanOfTheCurves) {
  fs::create_directories(dir_ / "moments" / "curves");
  for (const char* name : {"a.csv", "b.csv", "c.csv"}) fs::copy_file(kCurve, dir_ / "moments" / "curves" / name, fs::copy_options::overwrite_existing);
  json config = base_config({{"members", {member("p100.xyz"), member("p101.xyz"), member("p103.xyz")}}, {"likelihood", "moments"}});
  config["curves"][0].erase("file");
  config["curves"][0]["files"] = "curves/*.csv";
  const fit::FitConfig c = fit::read_fit_config(write_config("moments", config));
  const fit::ForwardModel model(c);
  fit::Objective objective(model, 1, nullptr);
  const fit::Evaluation e = objective.evaluate(c.parameters.initial_scaled());
  ASSERT_EQ(e.residuals.size(), 6);
  EXPECT_EQ(objective.data_count(), 2u);
  const Eigen::VectorXd mu = e.member_features[0].colwise().mean().transpose();
  const Eigen::VectorXd y = model.scaled_measured(0);
  for (Eigen::Index i = 0; i < 2; ++i) {
    EXPECT_NEAR(e.residuals[i], (mu[i] - y[i]) / std::sqrt(2.0 / 3.0), 1e-9 * (1.0 + std::abs(e.residuals[i]))) << i;
    EXPECT_EQ(e.residuals[2 + i], 0.0);
    EXPECT_EQ(e.residuals[4 + i], 0.0);
  }
  EXPECT_NEAR(e.log_det, 2.0 * std::log(2.0 / 3.0), 1e-12);
  EXPECT_NEAR(e.cost, e.chi_square + e.log_det, 1e-12);

  json one = base_config({{"members", {member("p100.xyz"), member("p101.xyz")}}, {"likelihood", "moments"}});
  std::string m = message(one, "moments_one_curve");
  EXPECT_TRUE(contains(m, "ensemble.likelihood") && contains(m, "at least 3 curves")) << m;
  one["ensemble"]["likelihood"] = "bootstrap";
  m = message(one, "likelihood_unknown");
  EXPECT_TRUE(contains(m, "ensemble.likelihood") && contains(m, "moments")) << m;
  json mixed = config;  // a fourth curve modelled with another dwell is not of the same sample
  mixed["curves"].push_back({{"file", kCurve}, {"axis", "time"}, {"noise_N", 1e-11}, {"scene_overrides", {{"protocol.dwell_s", 2e-9}}}});
  m = message(mixed, "moments");
  EXPECT_TRUE(contains(m, "ensemble.likelihood") && contains(m, "modelled alike")) << m;
}

// Population mode: "files" names every matching curve; no match is an error naming the key.
TEST_F(Ensemble, FilesPatternExpandsToEveryCurve) {
  fs::create_directories(dir_ / "population" / "curves");
  for (const char* name : {"a.csv", "b.csv"}) fs::copy_file(kCurve, dir_ / "population" / "curves" / name, fs::copy_options::overwrite_existing);
  json config = base_config({{"members", {member("p100.xyz"), member("p101.xyz")}}});
  config["curves"][0].erase("file");
  config["curves"][0]["files"] = "curves/*.csv";
  const fit::FitConfig c = fit::read_fit_config(write_config("population", config));
  ASSERT_EQ(c.curves.size(), 2u);
  EXPECT_TRUE(contains(c.curves[1].file, "b.csv"));
  const fit::ForwardModel model(c);
  EXPECT_EQ(model.scene_groups().size(), 1u) << "the two curves share one simulation per member";
  config["curves"][0]["files"] = "curves/*.txt";
  try {
    fit::read_fit_config(write_config("population", config));
    ADD_FAILURE() << "a pattern without a match was accepted";
  } catch (const InputError& e) {
    EXPECT_TRUE(contains(e.what(), "curves.0.files")) << e.what();
  }
}

}  // namespace
