// A fit configuration that names an instrument file directly.
//
// What the end-to-end test shows: fmt-jpk-fd_spot3-0192.jpk-force goes
// through the whole path (the JPK reader, the file's spring constant with its
// provenance in the report, the baseline subtraction, the approach segment on
// the piezo-height axis, the fitter, the report) with a tiny quasi-static
// scene whose only fit parameter is the offset of the displacement axis.
// What it does not show: anything physical. The curve is a cell indented by
// micrometres, not a soot aggregate; the scene is one particle under a
// sphere tip; the fitted offset is not checked against any truth.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../io/instrument/instrument_files.hpp"
#include "../support/scratch.hpp"
#include "../support/subprocess.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/fit/fit_config.hpp"
#include "sootfit/fit/forward_model.hpp"

namespace {

namespace fs = std::filesystem;
using sootfit::test::run_sootfit;
using sootfit::test::slurp;

std::string instrument(const std::string& name) { return sootfit::test::instrument_file(name); }

nlohmann::json offset_fit(const std::string& curve_file) {
  return {{"scene", std::string(SOOTFIT_SOURCE_DIR) + "/data/scenes/study_quasi_static/jump_to_contact.json"},
          // Coarser than the analytic check, and the file's cantilever: a forward run of about 0.1 s.
          {"scene_overrides",
           {{"cantilever.k_c_N_m", 0.0435}, {"protocol.step_m", 1e-9}, {"protocol.min_step_m", 1e-10},
            {"protocol.force_tolerance_N", 1e-13}, {"protocol.final_height_m", 3e-8}}},
          {"curves",
           {{{"file", curve_file},
             {"axis", "displacement"},
             {"segment", "approach"},
             {"model_segment", "approach"},
             {"baseline", true},
             {"noise_N", 2e-11},
             {"offset_m", 2.5e-6},
             {"fit_offset", {{"lower_m", 2.3e-6}, {"upper_m", 2.7e-6}}}}}},
          {"residual", {{"kind", "pointwise"}}},
          {"optimizer", {{"pipeline", {{{"method", "LN_BOBYQA"}, {"max_evaluations", 6}}}}, {"covariance", false}, {"threads", 1}}}};
}

TEST(InstrumentFit, AJpkForceCurveRunsEndToEnd) {
  const sootfit::test::ScratchDir dir("instrument_fit");
  sootfit::test::write_text(dir / "fit.json", offset_fit(instrument("fmt-jpk-fd_spot3-0192.jpk-force")).dump(2));
  const auto r = run_sootfit({"fit", (dir / "fit.json").string(), "-q"}, dir.path());
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 4) << r.err;  // 4: the small budget ran out
  const nlohmann::json report = nlohmann::json::parse(slurp(dir / "report.json"));
  EXPECT_TRUE(report.at("parameters").contains("curves.0.offset_m")) << report.at("parameters").dump();
  const auto& curve = report.at("curves").at(0);
  EXPECT_EQ(curve.at("n_points"), 2000);  // the approach segment
  const std::string calibration = curve.at("calibration");
  EXPECT_NE(calibration.find("spring constant 0.04349366641 N/m (file)"), std::string::npos) << calibration;
  EXPECT_NE(calibration.find("baseline subtracted"), std::string::npos) << calibration;
  EXPECT_NE(slurp(dir / "report.md").find("spring constant 0.04349366641 N/m (file)"), std::string::npos);
}

// The calibration curve has no sensitivity: refused naming it, accepted once given.
TEST(InstrumentFit, TheCalibrationCurveNeedsASensitivity) {
  const sootfit::test::ScratchDir dir("instrument_fit_calibration");
  nlohmann::json config = offset_fit(instrument("fmt-jpk-cl_calibration_force-save-2015.02.04-11.25.21.294.jpk-force"));
  sootfit::test::write_text(dir / "fit.json", config.dump(2));
  const auto r = run_sootfit({"fit", (dir / "fit.json").string(), "-q"}, dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no sensitivity"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "report.json"));
  // Given on the command line, for every instrument curve of the configuration.
  const auto given = run_sootfit({"fit", (dir / "fit.json").string(), "-q", "--sensitivity", "5e-8", "--spring-constant", "0.05"},
                                 dir.path());
  ASSERT_TRUE(given.exit_code == 0 || given.exit_code == 4) << given.err;
  const std::string calibration = nlohmann::json::parse(slurp(dir / "report.json")).at("curves").at(0).at("calibration");
  EXPECT_NE(calibration.find("sensitivity 5e-08 m/V (command line)"), std::string::npos) << calibration;
  // Or in the configuration's curve.
  config["curves"][0]["sensitivity_m_V"] = 5e-8;
  config["curves"][0]["spring_constant_N_m"] = 0.05;
  sootfit::test::write_text(dir / "fit.json", config.dump(2));
  const sootfit::fit::FitConfig fit = sootfit::fit::read_fit_config((dir / "fit.json").string());
  const sootfit::fit::ForwardModel model(fit);  // reads and prepares the curve
  EXPECT_EQ(model.curve(0).axis.size(), 2048u);
  EXPECT_NE(model.curve(0).calibration.find("sensitivity 5e-08 m/V (fit configuration)"), std::string::npos)
      << model.curve(0).calibration;
}

// A force map gives one measured curve per point, each with its own fitted offset.
TEST(InstrumentFit, AForceMapGivesOneCurvePerPoint) {
  const sootfit::test::ScratchDir dir("instrument_fit_map");
  sootfit::test::write_text(dir / "fit.json", offset_fit(instrument(sootfit::test::kJpkMap)).dump(2));
  const sootfit::fit::FitConfig fit = sootfit::fit::read_fit_config((dir / "fit.json").string());
  ASSERT_EQ(fit.curves.size(), 1u);  // the test map holds one point
  EXPECT_EQ(fit.curves[0].curve_index, 0u);
  EXPECT_EQ(fit.parameters.parameters.at(0).name, "curves.0.offset_m");
  const sootfit::fit::ForwardModel model(fit);
  EXPECT_EQ(model.curve(0).axis.size(), 12030u);  // the approach
}

// A key of an instrument file on a CSV curve is an unknown key.
TEST(InstrumentFit, InstrumentKeysAreRefusedOnTheProjectsCsv) {
  const sootfit::test::ScratchDir dir("instrument_fit_csv");
  nlohmann::json config = offset_fit(std::string(SOOTFIT_SOURCE_DIR) + "/data/curves/demo_single_particle_pull.csv");
  sootfit::test::write_text(dir / "fit.json", config.dump(2));
  EXPECT_THROW(sootfit::fit::read_fit_config((dir / "fit.json").string()), sootfit::InputError);
}

}  // namespace
