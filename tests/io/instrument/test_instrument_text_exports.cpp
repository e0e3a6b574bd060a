// JPK text exports (hand-made files in tests/io/instrument/data, in the
// layout JPK's software writes): the curve the CSV reader used to refuse
// ("no axis column found"), with its deflection as a force or in volts.
#include <gtest/gtest.h>

#include "sootfit/io/instrument/instrument_curve.hpp"
#include "sootfit/io/instrument/preprocess.hpp"
#include "instrument_files.hpp"

namespace {

using sootfit::io::read_instrument_file;

std::string data(const std::string& name) { return sootfit::test::instrument_test_file(name); }

TEST(InstrumentTextExports, JpkTextExportWithForce) {
  ASSERT_TRUE(sootfit::io::is_instrument_file(data("jpk_text_export_force.txt")));
  const auto curves = read_instrument_file(data("jpk_text_export_force.txt"));
  ASSERT_EQ(curves.size(), 1u);
  const auto& c = curves[0];
  ASSERT_EQ(c.points(), 12u);
  ASSERT_EQ(c.segments.size(), 2u);
  EXPECT_EQ(c.segments[1].name, "retract");
  EXPECT_EQ(c.segments[1].begin, 6u);
  EXPECT_DOUBLE_EQ(c.force_N[5], 1e-9);              // as written
  EXPECT_DOUBLE_EQ(c.height_piezo_m[0], 5e-6);
  EXPECT_DOUBLE_EQ(c.height_measured_m[0], 5.01e-6);
  EXPECT_DOUBLE_EQ(c.time_s[7], 0.007);              // seriesTime
  EXPECT_DOUBLE_EQ(*c.spring_constant_N_m.value, 0.05);
  EXPECT_DOUBLE_EQ(*c.sensitivity_m_V.value, 5e-8);
  EXPECT_DOUBLE_EQ(c.deflection_m[5], 1e-9 / 0.05);  // force / spring constant
  // A spring constant override rescales the force through the deflection.
  sootfit::io::CalibrationOverrides o;
  o.spring_constant_N_m = 0.1;
  EXPECT_DOUBLE_EQ(read_instrument_file(data("jpk_text_export_force.txt"), o)[0].force_N[5], 2e-9);
}

// The deflection in volts: V x sensitivity x spring constant.
TEST(InstrumentTextExports, JpkTextExportInVolts) {
  const auto curves = read_instrument_file(data("jpk_text_export_volts.txt"));
  const auto& c = curves[0];
  EXPECT_DOUBLE_EQ(c.signal[5], 0.4);
  EXPECT_DOUBLE_EQ(c.force_N[5], 0.4 * 5e-8 * 0.05);
  // As the fitter's measured curve: approach and retract on the piezo height, from the first point.
  const sootfit::io::MeasuredCurve m = sootfit::io::to_measured_curve(c, {});
  ASSERT_EQ(m.segments.size(), 2u);
  EXPECT_EQ(m.segments[0].name, "approach");
  EXPECT_DOUBLE_EQ(m.segments[0].axis[5], 4e-6 - 5e-6);
  EXPECT_EQ(m.axis_column, "height_piezo_m");
}

}  // namespace

namespace {

// A Nanoscope export (column names the CSV reader refused): Ex and Rt
// columns, the shorter retract ending in empty cells, the deflection in volts.
TEST(InstrumentTextExports, NanoscopeColumnNames) {
  ASSERT_TRUE(sootfit::io::is_instrument_file(data("nanoscope_export.txt")));
  sootfit::io::CalibrationOverrides o;
  o.sensitivity_m_V = 5e-8;
  o.spring_constant_N_m = 0.1;
  const auto curves = read_instrument_file(data("nanoscope_export.txt"), o);
  ASSERT_EQ(curves.size(), 1u);
  const auto& c = curves[0];
  EXPECT_EQ(c.format, "Bruker Nanoscope text export");
  ASSERT_EQ(c.segments.size(), 2u);
  EXPECT_EQ(c.segments[0].end, 8u);
  EXPECT_EQ(c.segments[1].end - c.segments[1].begin, 6u);
  EXPECT_DOUBLE_EQ(c.height_piezo_m[0], 100e-9);
  EXPECT_DOUBLE_EQ(c.height_piezo_m[8], 30e-9);  // the retract's first row
  EXPECT_DOUBLE_EQ(c.force_N[7], 1.0 * 5e-8 * 0.1);
}

}  // namespace
