// The instrument readers against what afmformats' own tests assert for the
// files in ../shared/data/afm/instruments/ (its README.md): a reader that
// agrees to the stated digits reads the file as the instrument's software does.
#include <algorithm>
#include <string>

#include <gtest/gtest.h>

#include "sootfit/core/errors.hpp"
#include "sootfit/io/instrument/instrument_curve.hpp"
#include "sootfit/io/instrument/preprocess.hpp"
#include "instrument_files.hpp"

namespace {

using sootfit::InputError;
using sootfit::io::CalibrationOverrides;
using sootfit::io::InstrumentCurve;
using sootfit::io::read_instrument_file;
using namespace sootfit::test;

std::string instrument(const std::string& name) { return instrument_file(name); }
const std::string& kCalibration = kJpkCalibration;
const std::string& kMap = kJpkMap;

std::string metadata(const InstrumentCurve& c, const std::string& key) {
  for (const auto& [k, v] : c.metadata)
    if (k == key) return v;
  return "";
}

std::string error_of(const std::string& path, const CalibrationOverrides& o = {}) {
  try {
    for (const auto& c : read_instrument_file(path, o)) sootfit::io::require_force(c);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// afmformats asserts these with ==: 16-17 significant digits; 4 ulps here.
TEST(InstrumentReaders, JpkForceCurveMatchesAfmformats) {
  const auto curves = read_instrument_file(instrument(kSpot3));
  ASSERT_EQ(curves.size(), 1u);
  const InstrumentCurve& c = curves[0];
  ASSERT_EQ(c.segments.size(), 2u);
  EXPECT_EQ(c.segments[0].name, "extend");
  EXPECT_EQ(c.segments[1].name, "retract");
  EXPECT_DOUBLE_EQ(*c.spring_constant_N_m.value, 0.043493666407368466);
  EXPECT_EQ(c.spring_constant_N_m.source, "file");
  EXPECT_DOUBLE_EQ(c.force_N[0], -5.145579192349918e-10);               // vDeflection as force
  EXPECT_DOUBLE_EQ(c.height_piezo_m[0], 2.8783223430683289e-05);        // height, calibrated slot
  EXPECT_DOUBLE_EQ(c.height_measured_m[0], 2.2815672438768612e-05);     // strainGaugeHeight
  // Point count and duration: the sums of the segments'.
  EXPECT_EQ(c.points(), 4000u);
  EXPECT_EQ(c.segments[0].end - c.segments[0].begin + c.segments[1].end - c.segments[1].begin, 4000u);
  EXPECT_DOUBLE_EQ(*c.segments[0].duration_s + *c.segments[1].duration_s, 2 * 0.9999999999999998);
  EXPECT_NEAR(c.time_s.back(), 2.0, 1e-3);
  // The same file through the conversion chain's nominal slot: 4.9574279773415606e-05 m
  // (afmformats' "height in the txt files"); calibrated = nominal x 0.580608.
  EXPECT_DOUBLE_EQ(c.height_piezo_m[0] / 0.580608, 4.9574279773415606e-05);
  // z range 4.280850000996709e-06 m (relative 1e-6): the piezo height's span.
  const auto [lo, hi] = std::minmax_element(c.height_piezo_m.begin(), c.height_piezo_m.end());
  EXPECT_NEAR(*hi - *lo, 4.280850000996709e-06, 1e-6 * 4.280850000996709e-06);
}

TEST(InstrumentReaders, JpkForceMapCurveZero) {
  const auto curves = read_instrument_file(instrument(kMap));
  ASSERT_GE(curves.size(), 1u);
  EXPECT_DOUBLE_EQ(curves[0].force_N[0], -4.7426862623854873e-10);
  EXPECT_DOUBLE_EQ(curves[0].height_measured_m[0], 7.0554296897149161e-05);
  EXPECT_EQ(curves[0].segments.size(), 2u);
}

// The calibration curve has neither sensitivity nor spring constant.
TEST(InstrumentReaders, JpkCalibrationCurveNeedsASensitivity) {
  const std::string path = instrument(kCalibration);
  const std::string error = error_of(path);
  EXPECT_NE(error.find("no sensitivity"), std::string::npos) << error;
  EXPECT_NE(error.find(kCalibration), std::string::npos) << error;
  // A sensitivity gives the deflection; the force needs the spring constant too.
  CalibrationOverrides o;
  o.sensitivity_m_V = 5e-8;
  const auto with_sensitivity = read_instrument_file(path, o);
  ASSERT_FALSE(with_sensitivity[0].deflection_m.empty());
  EXPECT_EQ(with_sensitivity[0].sensitivity_m_V.source, "command line");
  EXPECT_DOUBLE_EQ(with_sensitivity[0].deflection_m[0], with_sensitivity[0].signal[0] * 5e-8);
  EXPECT_EQ(error_of(path, o).find("no sensitivity"), std::string::npos);
  EXPECT_NE(error_of(path, o).find("no spring constant"), std::string::npos);
  o.spring_constant_N_m = 0.05;
  EXPECT_EQ(error_of(path, o), "");
  const auto calibrated = read_instrument_file(path, o);
  EXPECT_DOUBLE_EQ(calibrated[0].force_N[0], calibrated[0].signal[0] * 5e-8 * 0.05);
}

TEST(InstrumentReaders, AsylumIgorWaveMatchesAfmformats) {
  const auto curves = read_instrument_file(instrument(kIgor));
  ASSERT_EQ(curves.size(), 1u);
  const InstrumentCurve& c = curves[0];
  EXPECT_EQ(*c.sensitivity_m_V.value, 2.0364e-07);
  EXPECT_EQ(*c.spring_constant_N_m.value, 0.31451);
  EXPECT_EQ(metadata(c, "TriggerPoint"), "1.8e-07");  // the setpoint
  EXPECT_EQ(c.points(), 10097u);
  EXPECT_NEAR(*std::max_element(c.force_N.begin(), c.force_N.end()), 1.778407e-07, 1e-7 * 1.778407e-07);
  EXPECT_NEAR(*std::min_element(c.height_measured_m.begin(), c.height_measured_m.end()), -1.0322237e-06,
              1e-7 * 1.0322237e-06);
  EXPECT_EQ(metadata(c, "Time"), "18:18:49");
}

TEST(InstrumentReaders, NtmdtNeedsTheUsersCalibration) {
  const std::string path = instrument(kNtmdt);
  EXPECT_NE(error_of(path).find("no sensitivity"), std::string::npos);
  CalibrationOverrides o;
  o.spring_constant_N_m = 0.055;
  o.sensitivity_m_V = 61;
  const auto curves = read_instrument_file(path, o);
  ASSERT_EQ(curves.size(), 1u);
  const InstrumentCurve& c = curves[0];
  EXPECT_EQ(c.points(), 1644u);
  // The maximum force is the last point of the first segment.
  const auto top = std::max_element(c.force_N.begin(), c.force_N.end()) - c.force_N.begin();
  EXPECT_EQ(static_cast<std::size_t>(top), c.segments[0].end - 1);
}

TEST(InstrumentReaders, AfmWorkshopWithForce) {
  const auto curves = read_instrument_file(instrument(kWorkshopForce));
  ASSERT_EQ(curves.size(), 1u);
  EXPECT_DOUBLE_EQ(curves[0].force_N[0], 1276.4373e-9);
  EXPECT_EQ(metadata(curves[0], "date"), "2020-02-14");
  EXPECT_EQ(metadata(curves[0], "time"), "13:41:26");
}

TEST(InstrumentReaders, AfmWorkshopDeflectionOnlyNeedsACalibration) {
  const std::string path = instrument(kWorkshopVolts);
  const std::string error = error_of(path);
  EXPECT_NE(error.find("no sensitivity"), std::string::npos) << error;
  EXPECT_NE(error.find("no spring constant"), std::string::npos) << error;
  CalibrationOverrides o;
  o.spring_constant_N_m = 20;
  o.sensitivity_m_V = 0.01e-6;
  const auto curves = read_instrument_file(path, o);
  EXPECT_DOUBLE_EQ(curves[0].force_N[0], 0.6861 * 0.01e-6 * 20);
}

// Each file is recognised by its content too, whatever its name.
TEST(InstrumentReaders, EveryFileIsAnInstrumentFile) {
  for (const auto& name : {kSpot3, kCalibration, kMap, kIgor, kNtmdt, kWorkshopForce, kWorkshopVolts})
    EXPECT_TRUE(sootfit::io::is_instrument_file(instrument(name))) << name;
  EXPECT_FALSE(sootfit::io::is_instrument_file(std::string(SOOTFIT_SOURCE_DIR) + "/data/curves/demo_single_particle_pull.csv"));
}

// The cell curve: a baseline on the approach and a contact point before the maximum.
TEST(InstrumentReaders, BaselineAndContactPointOfTheCellCurve) {
  const auto curves = read_instrument_file(instrument(kSpot3));
  const sootfit::io::CurveAnalysis a = sootfit::io::analyse_curve(curves[0]);
  EXPECT_TRUE(a.problems.empty()) << a.problems.front();
  ASSERT_TRUE(a.baseline.fitted);
  ASSERT_TRUE(a.contact.found);
  EXPECT_EQ(a.baseline.begin, 0u);
  EXPECT_LT(a.baseline.end, a.contact.index);
  EXPECT_LT(a.contact.index, curves[0].segments[0].end);
  // The baseline's residual noise is far below the approach's peak force (about 1 nN).
  EXPECT_LT(a.baseline.noise_N, 5e-11);
}

}  // namespace
