// `sootfit curves`: lists the curves of instrument files and writes one CSV
// and one PNG per curve and curves.json; bad input exits 2 and writes nothing.
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../io/instrument/instrument_files.hpp"
#include "../support/scratch.hpp"
#include "../support/subprocess.hpp"

namespace {

namespace fs = std::filesystem;
using sootfit::test::RunResult;
using sootfit::test::run_sootfit;
using sootfit::test::ScratchDir;
using sootfit::test::slurp;

std::string instrument(const std::string& name) { return sootfit::test::instrument_file(name); }

TEST(CurvesCli, WritesACsvAPlotAndTheJsonPerCurve) {
  const ScratchDir dir("curves_cli");
  const fs::path out = dir / "out";
  const RunResult r = run_sootfit({"curves", instrument("fmt-jpk-fd_spot3-0192.jpk-force"),
                                   instrument("fmt-ntmdt-txt-fd_2015_01_17_gel4-0,1_mQ_adh_6B_Curve_DFL_Height_51.txt"),
                                   "-o", out.string()},
                                  dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("segment 1 retract: 2000 points"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("cannot be fitted: missing calibration: no sensitivity"), std::string::npos) << r.out;
  const std::string csv = slurp(out / "fmt-jpk-fd_spot3-0192_0.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "time_s,height_piezo_m,height_measured_m,deflection_m,force_N,segment");
  EXPECT_NE(csv.find("\n0,2.878322343068329e-05,2.2815672438768612e-05,"), std::string::npos);
  // NT-MDT without a calibration: no deflection, no force, no time.
  const std::string nt = slurp(out / "fmt-ntmdt-txt-fd_2015_01_17_gel4-0,1_mQ_adh_6B_Curve_DFL_Height_51_0.csv");
  EXPECT_EQ(nt.substr(0, nt.find('\n')), "height_measured_m,segment");
  const nlohmann::json j = nlohmann::json::parse(slurp(out / "curves.json"));
  ASSERT_EQ(j.at("curves").size(), 2u);
  const auto& c = j.at("curves").at(0);
  EXPECT_EQ(c.at("points"), 4000);
  EXPECT_EQ(c.at("spring_constant_N_m").at("source"), "file");
  EXPECT_DOUBLE_EQ(c.at("spring_constant_N_m").at("value").get<double>(), 0.043493666407368466);
  EXPECT_EQ(c.at("segments").at(1).at("name"), "retract");
  EXPECT_TRUE(c.at("fittable").get<bool>());
  EXPECT_FALSE(c.at("contact_point").is_null());
  EXPECT_FALSE(j.at("curves").at(1).at("fittable").get<bool>());
  if (fs::exists(out / "fmt-jpk-fd_spot3-0192_0.png")) {  // gnuplot may be missing: a warning then
    EXPECT_EQ(slurp(out / "fmt-jpk-fd_spot3-0192_0.png").substr(1, 3), "PNG");
  }
}

TEST(CurvesCli, OverridesOnTheCommandLineAreReportedAsSuch) {
  const ScratchDir dir("curves_cli_override");
  const fs::path out = dir / "out";
  const RunResult r = run_sootfit({"curves", instrument("fmt-jpk-cl_calibration_force-save-2015.02.04-11.25.21.294.jpk-force"),
                                   "--sensitivity", "5e-8", "--spring-constant", "0.05", "-o", out.string(), "--no-plots"},
                                  dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(slurp(out / "curves.json"));
  EXPECT_EQ(j.at("curves").at(0).at("sensitivity_m_V").at("source"), "command line");
  const std::string csv = slurp(out / "fmt-jpk-cl_calibration_force-save-2015.02.04-11.25.21.294_0.csv");
  EXPECT_NE(csv.substr(0, csv.find('\n')).find("deflection_m,force_N"), std::string::npos);
}

// Every file of ../shared/data/afm/instruments/ reads (README there).
TEST(CurvesCli, ReadsEveryInstrumentFile) {
  const ScratchDir dir("curves_cli_all");
  std::vector<std::string> args = {"curves"};
  for (const std::string* name : {&sootfit::test::kSpot3, &sootfit::test::kJpkCalibration, &sootfit::test::kJpkMap,
                                  &sootfit::test::kIgor, &sootfit::test::kNtmdt, &sootfit::test::kWorkshopForce,
                                  &sootfit::test::kWorkshopVolts})
    args.push_back(instrument(*name));
  for (const char* a : {"-o", "out", "--no-plots"}) args.push_back(a);
  const RunResult r = run_sootfit(args, dir.path(), {.working_dir = dir.path()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(slurp(dir / "out/curves.json")).at("curves").size(), 7u);
}

// One bad file among good ones: exit 2 naming it, and nothing written (not even the folder).
TEST(CurvesCli, BadInputWritesNothing) {
  const ScratchDir dir("curves_cli_bad");
  sootfit::test::write_text(dir / "broken.jpk-force", "PK\x03\x04 not really a zip");
  const fs::path out = dir / "out";
  const RunResult r = run_sootfit({"curves", instrument("fmt-jpk-fd_spot3-0192.jpk-force"), (dir / "broken.jpk-force").string(),
                                   "-o", out.string()},
                                  dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find((dir / "broken.jpk-force").string() + ": not a readable zip archive"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
