// The "error against run time" study (suite `Study`): the fidelity sweep on
// the one-particle pull-off scene (data/scenes/single_particle_pull.json,
// shortened as in the Fitter suite: dwell 1 ns, final height 43 nm; about
// 20 ms per forward run at the automatic dt, 20 runs), its report files, the
// curve comparison, the command line, and the pipelines mode on a one-parameter
// fit with one seed and small budgets (about 3 s).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../support/scratch.hpp"
#include "../support/subprocess.hpp"
#include "sootfit/fit/fit_config.hpp"
#include "sootfit/fit/study.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace sootfit;
using sootfit::test::RunResult;
using sootfit::test::run_sootfit;
using sootfit::test::slurp;

const std::string kScene = std::string(SOOTFIT_SOURCE_DIR) + "/data/scenes/single_particle_pull.json";
const std::string kCurve = std::string(SOOTFIT_SOURCE_DIR) + "/data/curves/demo_single_particle_pull.csv";
const std::vector<std::string> kShorten = {"protocol.final_height_m=4.3e-8", "protocol.dwell_s=1e-9"};

// Below a fraction dt/limit of about 0.35 the dt error of this curve does not
// fall smoothly: it sits on a floor of about 0.05-0.15 % of the peak force,
// set by where the tip-particle contact falls on the step grid (measured
// against a reference at 0.00625 of the limit: 0.0365 %, 0.0553 %, 0.135 %,
// 0.0442 %, 0.0759 % for 0.025, 0.05, 0.1, 0.2, 0.35). Growth is checked
// above that floor.
constexpr double kEventTimingFloor = 0.002;

std::string first_line(const fs::path& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

bool is_png(const fs::path& path) { return slurp(path).rfind("\x89PNG\r\n\x1a\n", 0) == 0; }

std::vector<const fit::FidelityRow*> rows_of(const fit::FidelityStudy& study, const std::string& knob) {
  std::vector<const fit::FidelityRow*> rows;
  for (const fit::FidelityRow& r : study.rows)
    if (r.knob == knob) rows.push_back(&r);
  return rows;
}

class Study : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_.emplace("study");
    dir_ = scratch_->path();
    fit::FidelityOptions options;
    for (const std::string& s : kShorten) options.overrides.push_back(io::SceneOverride::parse(s));
    study_ = fit::run_fidelity_study(kScene, options);
    fit::write_fidelity_report((dir_ / "fidelity").string(), study_);
  }
  static void TearDownTestSuite() { scratch_.reset(); }

  static std::optional<sootfit::test::ScratchDir> scratch_;
  static fs::path dir_;
  static fit::FidelityStudy study_;
};

std::optional<sootfit::test::ScratchDir> Study::scratch_;
fs::path Study::dir_;
fit::FidelityStudy Study::study_;

TEST_F(Study, EveryKnobIsSweptWithOneReference) {
  ASSERT_TRUE(study_.complete);
  const std::vector<std::string> knobs = fit::study_knobs(study_);
  EXPECT_EQ(knobs, (std::vector<std::string>{"dt_fraction", "speed_factor", "cutoff_gap_R", "filter_every_steps"}));
  const std::map<std::string, double> reference = {
      {"dt_fraction", 0.05}, {"speed_factor", 1.0}, {"cutoff_gap_R", 1.0}, {"filter_every_steps", 1.0}};
  for (const std::string& knob : knobs) {
    int references = 0;
    for (const fit::FidelityRow* r : rows_of(study_, knob)) {
      if (!r->reference) continue;
      ++references;
      EXPECT_EQ(r->value, reference.at(knob)) << knob;
    }
    EXPECT_EQ(references, 1) << knob;
  }
  // 6 listed dt fractions plus the scene's own (the automatic dt, 0.165 of the limit).
  EXPECT_EQ(rows_of(study_, "dt_fraction").size(), 7u);
  EXPECT_EQ(study_.rows.size(), 7u + 4u + 4u + 4u);
}

TEST_F(Study, ReferenceRowsHaveZeroError) {
  for (const fit::FidelityRow& r : study_.rows) {
    if (!r.reference) continue;
    EXPECT_EQ(r.rms_error_rel, 0.0) << r.knob;
    EXPECT_EQ(r.max_error_rel, 0.0) << r.knob;
    EXPECT_GT(r.peak_force_N, 1e-11) << r.knob;  // the pull-off force is about 1.5e-10 N
  }
}

TEST_F(Study, ErrorsAreFinite) {
  for (const fit::FidelityRow& r : study_.rows) {
    EXPECT_TRUE(r.failure.empty()) << r.knob << " " << r.value << ": " << r.failure;
    EXPECT_TRUE(std::isfinite(r.rms_error_rel)) << r.knob << " " << r.value;
    EXPECT_TRUE(std::isfinite(r.max_error_rel)) << r.knob << " " << r.value;
    EXPECT_LE(r.rms_error_rel, r.max_error_rel) << r.knob << " " << r.value;
    EXPECT_GT(r.wall_seconds, 0.0);
    EXPECT_GT(r.cpu_seconds, 0.0);
    EXPECT_GT(r.steps, 0u);
    if (!r.reference) EXPECT_GT(r.max_error_rel, 0.0) << r.knob << " " << r.value << " changed nothing";
  }
}

// The error grows with dt (non-strictly), beyond the event-timing floor; the
// coarsest step is the worst, clearly above the floor; steps fall as 1/dt.
TEST_F(Study, DtErrorGrowsWithDt) {
  const std::vector<const fit::FidelityRow*> rows = rows_of(study_, "dt_fraction");
  ASSERT_GE(rows.size(), 3u);
  for (std::size_t j = 1; j < rows.size(); ++j) {
    EXPECT_GT(rows[j]->value, rows[j - 1]->value);
    EXPECT_LT(rows[j]->steps, rows[j - 1]->steps);
    for (std::size_t i = 0; i < j; ++i)
      EXPECT_GE(rows[j]->max_error_rel, rows[i]->max_error_rel - kEventTimingFloor)
          << "dt fraction " << rows[j]->value << " vs " << rows[i]->value;
  }
  for (std::size_t i = 0; i + 1 < rows.size(); ++i) EXPECT_GT(rows.back()->max_error_rel, rows[i]->max_error_rel);
  EXPECT_GT(rows.back()->max_error_rel, kEventTimingFloor);
}

// The speed knob keeps the tip path: no mismatch note, and fewer steps at
// higher speed.
TEST_F(Study, SpeedKnobKeepsThePath) {
  for (const std::string& n : study_.notes) EXPECT_EQ(n.find("tip paths differ"), std::string::npos) << n;
  const std::vector<const fit::FidelityRow*> rows = rows_of(study_, "speed_factor");
  ASSERT_EQ(rows.size(), 4u);
  for (std::size_t k = 1; k < rows.size(); ++k)
    EXPECT_NEAR(static_cast<double>(rows[k]->steps) * rows[k]->value, static_cast<double>(rows[0]->steps), 8.0);
}

TEST_F(Study, CsvHasTheHeaderAndOneRowPerSetting) {
  const fs::path csv = dir_ / "fidelity" / "study.csv";
  EXPECT_EQ(first_line(csv), "knob,value,wall_seconds,steps,rms_error_rel,max_error_rel");
  std::ifstream in(csv);
  std::size_t lines = 0;
  for (std::string line; std::getline(in, line);) ++lines;
  EXPECT_EQ(lines, study_.rows.size() + 1);
}

TEST_F(Study, MarkdownHasATablePerKnobAndTheRecommendation) {
  const std::string md = slurp(dir_ / "fidelity" / "study.md");
  for (const std::string& knob : fit::study_knobs(study_)) EXPECT_NE(md.find("## " + knob), std::string::npos) << knob;
  const std::size_t at = md.find("**Recommendation**");
  ASSERT_NE(at, std::string::npos) << md;
  const std::string line = md.substr(at, md.find('\n', at) - at);
  for (const std::string& knob : fit::study_knobs(study_)) {
    const fit::FidelityRow* r = fit::recommended(study_, knob);
    ASSERT_NE(r, nullptr) << knob;  // the reference at least qualifies
    EXPECT_LT(r->max_error_rel, 0.02) << knob;
    EXPECT_NE(line.find(knob), std::string::npos) << line;
  }
  EXPECT_TRUE(is_png(dir_ / "fidelity" / "study.png"));
}

TEST_F(Study, CurveErrorIsRelativeToThePeakOnTheReferenceAxis) {
  const std::vector<double> axis = {0, 1, 2, 3};
  const std::vector<double> ref = {0, -2, -4, 0};
  const fit::CurveError same = fit::curve_error(axis, ref, axis, ref);
  EXPECT_EQ(same.rms_rel, 0.0);
  EXPECT_EQ(same.max_rel, 0.0);
  EXPECT_EQ(same.peak_N, 4.0);
  // A test curve on another axis, off by 1 at axis value 2 only: interpolated
  // at 0..3 it differs by 0, 0.5, 1, 0.
  const fit::CurveError off = fit::curve_error(axis, ref, {0, 2, 3}, {0, -3, 0});
  EXPECT_DOUBLE_EQ(off.max_rel, 1.0 / 4.0);
  EXPECT_DOUBLE_EQ(off.rms_rel, std::sqrt((0.25 + 1.0) / 4.0) / 4.0);
}

// The command line, with short lists: exit 0 and the three files.
TEST_F(Study, CommandLineWritesTheFiles) {
  const fs::path out = dir_ / "cli";
  std::vector<std::string> args{"study", "fidelity", kScene};
  for (const std::string& s : kShorten) args.insert(args.end(), {"--set", s});
  args.insert(args.end(), {"--dt-fractions", "0.1,0.3", "--no-scene-dt", "--speed-factors", "1,2", "--cutoffs", "1,0.5",
                           "--filter-steps", "1,4", "-q", "-o", out.string()});
  const RunResult r = run_sootfit(args, dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(first_line(out / "study.csv"), "knob,value,wall_seconds,steps,rms_error_rel,max_error_rel");
  EXPECT_NE(slurp(out / "study.md").find("**Recommendation**"), std::string::npos);
  EXPECT_TRUE(is_png(out / "study.png"));
  // A bad override is bad input (exit 2).
  const RunResult bad =
      run_sootfit({"study", "fidelity", kScene, "--set", "time.dt_s=-1", "-q", "-o", (dir_ / "bad").string()}, dir_);
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
}

// The pipelines mode on a tiny fit: one parameter, one seed, small budgets.
TEST_F(Study, PipelinesModeRunsAndWritesItsFiles) {
  const fs::path folder = dir_ / "tiny_fit";
  fs::create_directories(folder);
  const json config = {
      {"scene", kScene},
      {"scene_overrides", {{"protocol.final_height_m", 4.3e-8}, {"protocol.dwell_s", 1e-9}}},
      {"curves", json::array({{{"file", kCurve}, {"axis", "time"}, {"noise_N", 1e-11}}})},
      {"residual", {{"kind", "pointwise"}}},
      {"parameters", {{"hamaker.substrate.A_J", {{"initial", 2e-19}, {"lower", 1e-20}, {"upper", 2e-18}, {"scale", "log"}}}}},
      {"optimizer", {{"threads", 1}, {"pipeline", json::array({{{"method", "ceres"}}})}}},
  };
  std::ofstream(folder / "fit.json") << config.dump(2) << "\n";
  const fit::FitConfig c = fit::read_fit_config((folder / "fit.json").string());
  fit::PipelineBudgets budgets;
  budgets.global_evaluations = 10;
  budgets.local_evaluations = 20;
  budgets.ceres_iterations = 5;
  fit::RecoveryOptions options;
  options.truth = {{"hamaker.substrate.A_J", 1e-19}};
  options.noise_N = 1e-11;
  options.seeds = 1;
  options.threads = 1;
  options.work_dir = (folder / "study" / "recovery_curves").string();
  const std::vector<fit::PipelineSpec> pipelines = fit::default_pipelines(c, budgets);
  ASSERT_EQ(pipelines.size(), 5u);
  EXPECT_EQ(pipelines[3].name, "GN_DIRECT_L+ceres");
  ASSERT_EQ(pipelines[3].stages.size(), 2u);
  EXPECT_EQ(pipelines[3].stages[0].max_evaluations, 10);
  EXPECT_EQ(pipelines[3].stages[1].max_iterations, 5);
  const fit::PipelineStudy study = fit::run_pipeline_study(c, pipelines, options);
  ASSERT_EQ(study.rows.size(), 5u);
  for (const fit::PipelineRow& r : study.rows) {
    EXPECT_EQ(r.recovery.seeds, 1) << r.pipeline.name;
    EXPECT_TRUE(std::isfinite(r.mean_relative_error)) << r.pipeline.name;
    EXPECT_LT(r.mean_relative_error, 0.05) << r.pipeline.name;  // 1 parameter, sigma about 0.4 %
    EXPECT_GT(r.mean_evaluations, 0.0) << r.pipeline.name;
    EXPECT_GT(r.mean_wall_seconds, 0.0) << r.pipeline.name;
  }
  const fs::path out = folder / "study";
  fit::write_pipeline_report(out.string(), study);
  EXPECT_EQ(first_line(out / "pipelines.csv"), "pipeline,stages,mean_relative_error,coverage,evaluations,wall_seconds");
  const std::string md = slurp(out / "pipelines.md");
  for (const fit::PipelineSpec& p : pipelines) EXPECT_NE(md.find("| " + p.name + " |"), std::string::npos) << p.name;
  EXPECT_TRUE(is_png(out / "pipelines.png"));
}

}  // namespace

// The quasi-static knobs on the jump-to-contact scene (about 0.1 s a run):
// step_m, force_tolerance_N and min_step_m are swept with their finest
// setting as the reference, the speed knob is left out with a note, and the
// curves compare on the base travel: at a quarter of min_step_m the snaps
// sit within a step of each other, so away from them every setting agrees
// with the reference to far better than 1 % of the 0.12 nN pull-off.
TEST(StudyQuasiStatic, TheQuasiStaticKnobsAreSweptOnTheBaseTravel) {
  fit::FidelityOptions options;
  options.dt_fractions = {0.5};
  options.include_scene_dt = false;
  options.cutoff_multiples = {};
  options.step_factors = {0.5, 1};
  options.force_tolerance_factors = {0.5, 1};
  options.min_step_factors = {0.5, 1};
  const fit::FidelityStudy study =
      fit::run_fidelity_study(std::string(SOOTFIT_SOURCE_DIR) + "/data/scenes/study_quasi_static/jump_to_contact.json", options);
  ASSERT_TRUE(study.complete);
  for (const std::string knob : {"step_factor", "force_tolerance_factor", "min_step_factor"}) {
    int rows = 0, references = 0;
    for (const fit::FidelityRow& r : study.rows) {
      if (r.knob != knob) continue;
      ++rows;
      references += r.reference ? 1 : 0;
      if (r.reference) EXPECT_EQ(r.value, 0.5) << knob;
      EXPECT_LT(r.rms_error_rel, 0.01) << knob << " " << r.value;
    }
    EXPECT_EQ(rows, 2) << knob;
    EXPECT_EQ(references, 1) << knob;
  }
  EXPECT_TRUE(std::any_of(study.notes.begin(), study.notes.end(),
                          [](const std::string& n) { return n.find("speed_factor: skipped") != std::string::npos; }));
  EXPECT_NE(fit::recommended(study, "step_factor"), nullptr);
}

TEST(StudyQuasiStatic, CurveErrorLeavesOutTheSamplesNearASnap) {
  // A jump at 1.0 in the reference and at 1.1 in the test: wrong by 1 between them.
  const std::vector<double> axis{0, 0.5, 1.0, 1.05, 1.2, 2};
  const std::vector<double> ref{0, 0, 1, 1, 1, 1};
  const fit::CurveError all = fit::curve_error(axis, ref, {0, 1.1, 1.1000001, 2}, {0, 0, 1, 1});
  EXPECT_NEAR(all.max_rel, 1.0, 0.01);
  const fit::CurveError away = fit::curve_error(axis, ref, {0, 1.1, 1.1000001, 2}, {0, 0, 1, 1}, {1.0, 1.1}, 0.1);
  EXPECT_NEAR(away.max_rel, 0.0, 1e-6);
}

// `sootfit study quasi_static` names in its report the command that made it:
// the scenes, the folder and the speeds given (the defaults stay implicit).
TEST(StudyQuasiStatic, TheReportNamesTheCommandThatMadeIt) {
  const sootfit::test::ScratchDir scratch("study_quasi_static_cli");
  const std::string scene = std::string(SOOTFIT_SOURCE_DIR) + "/data/scenes/study_quasi_static/dimer.json";
  const fs::path out = scratch.path() / "one_speed";
  const RunResult r = run_sootfit({"study", "quasi_static", scene, "-o", out.string(), "--speeds", "1", "-q"}, scratch.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string expected =
      "Made by `sootfit study quasi_static " + scene + " -o " + out.string() + " --speeds 1` (";
  EXPECT_NE(slurp(out / "study.md").find(expected), std::string::npos) << slurp(out / "study.md").substr(0, 400);
}
