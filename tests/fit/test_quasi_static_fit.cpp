// The fitter on quasi-static scenes (suite `QuasiStaticFit`): a synthetic
// quasi-static curve (sootfit synth) of the jump-to-contact scene at A_tip =
// 1e-19 J, with 1e-13 N of noise, fitted back through `sootfit fit` on the
// displacement axis. About 0.1 s a forward run.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../support/scratch.hpp"
#include "../support/subprocess.hpp"

namespace {

namespace fs = std::filesystem;
using sootfit::test::RunResult;
using sootfit::test::run_sootfit;
using sootfit::test::slurp;

const std::string kScene = std::string(SOOTFIT_SOURCE_DIR) + "/data/scenes/study_quasi_static/jump_to_contact.json";

void write_fit(const fs::path& dir, const std::string& axis) {
  const nlohmann::json config = {
      {"scene", kScene},
      {"curves",
       {{{"file", (dir / "curve.csv").string()}, {"axis", axis}, {"noise_N", 1e-13}, {"segment", "retract"}, {"model_segment", "retract"}}}},
      {"residual", {{"kind", "pointwise"}}},
      {"parameters", {{"hamaker.tip.A_J", {{"initial", 2e-19}, {"lower", 3e-20}, {"upper", 1e-18}, {"scale", "log"}}}}},
      {"optimizer", {{"pipeline", {{{"method", "LN_BOBYQA"}, {"max_evaluations", 40}}}}}}};
  sootfit::test::write_text(dir / "fit.json", config.dump(2));
}

}  // namespace

// The curve carries A_tip through the jump-in position, the attraction before
// it and the pull-off plateau F(h0) (proportional to A): the fit must land
// within 1 % of the truth (the noise alone allows far less).
TEST(QuasiStaticFit, RecoversTheTipHamakerConstantOnTheDisplacementAxis) {
  const sootfit::test::ScratchDir dir("quasi_static_fit");
  RunResult r = run_sootfit({"synth", kScene, "--set", "hamaker.tip.A_J=1e-19", "--noise", "1e-13", "--seed", "5", "-o",
                             (dir / "curve.csv").string()},
                            dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(slurp(dir / "curve.csv").find("time_s"), std::string::npos) << "a quasi-static curve has no time axis";
  write_fit(dir.path(), "displacement");
  r = run_sootfit({"fit", (dir / "fit.json").string()}, dir.path());
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 4) << r.err;
  const nlohmann::json report = nlohmann::json::parse(slurp(dir / "report.json"));
  const double fitted = report.at("parameters").at("hamaker.tip.A_J").at("value").get<double>();
  EXPECT_NEAR(fitted, 1e-19, 1e-21) << report.at("parameters").dump();
}

// A model run whose relaxations run out of max_relax_steps (20 steps here,
// where an equilibrium takes hundreds) has rows that are not equilibria: the
// fit's report says so, naming the curve and the key.
TEST(QuasiStaticFit, UnrelaxedModelRowsAreWarned) {
  const sootfit::test::ScratchDir dir("quasi_static_fit_unrelaxed");
  RunResult r = run_sootfit({"synth", kScene, "--noise", "1e-13", "-o", (dir / "curve.csv").string()}, dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  write_fit(dir.path(), "displacement");
  nlohmann::json config = nlohmann::json::parse(slurp(dir / "fit.json"));
  config["scene_overrides"] = {{"protocol.max_relax_steps", 20}};
  config["optimizer"]["pipeline"] = {{{"method", "LN_BOBYQA"}, {"max_evaluations", 1}}};
  sootfit::test::write_text(dir / "fit.json", config.dump(2));
  r = run_sootfit({"fit", (dir / "fit.json").string(), "-q"}, dir.path());
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 4) << r.err;
  const nlohmann::json report = nlohmann::json::parse(slurp(dir / "report.json"));
  bool warned = false;
  for (const auto& w : report.at("warnings")) {
    warned = warned || w.get<std::string>().find("are not equilibria (their relaxation ran out of protocol.max_relax_steps)") !=
                           std::string::npos;
  }
  EXPECT_TRUE(warned) << report.at("warnings").dump();
}

TEST(QuasiStaticFit, ATimeAxisIsRefused) {
  const sootfit::test::ScratchDir dir("quasi_static_fit_time");
  sootfit::test::write_text(dir / "curve.csv", "time_s,force_N,segment\n0,0,retract\n1e-9,1e-12,retract\n2e-9,0,retract\n");
  write_fit(dir.path(), "time");
  const RunResult r = run_sootfit({"fit", (dir / "fit.json").string()}, dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("no time axis"), std::string::npos) << r.err;
}
