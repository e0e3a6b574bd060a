// Preprocessing of instrument curves on made-up curves whose answer is known:
// a baseline with an offset and a slope, a contact at a known point, a flat
// curve (no contact), a clipped deflection (saturated), the separation axis.
#include <algorithm>

#include <gtest/gtest.h>

#include "sootfit/io/instrument/preprocess.hpp"

namespace {

using sootfit::io::InstrumentCurve;

// 200 approach points from 2 um down to 0 (10 nm apart) and 200 retract
// points back: force = 1e-10 N + 1e-5 N/m x height before contact at
// height 0.5 um, plus 0.01 N/m x indentation after it; no noise.
InstrumentCurve made_up(double stiffness_N_m = 0.01) {
  InstrumentCurve c;
  c.file = "made-up";
  const auto force = [&](double h) { return 1e-10 + 1e-5 * h + (h < 0.5e-6 ? stiffness_N_m * (0.5e-6 - h) : 0.0); };
  for (int i = 0; i < 200; ++i) c.height_piezo_m.push_back(2e-6 - 1e-8 * i);
  for (int i = 0; i < 200; ++i) c.height_piezo_m.push_back(1e-8 * i);
  for (double h : c.height_piezo_m) c.force_N.push_back(force(h));
  c.deflection_m = c.force_N;
  for (double& d : c.deflection_m) d /= 0.1;  // a spring constant of 0.1 N/m
  c.segment.assign(200, 0);
  c.segment.insert(c.segment.end(), 200, 1);
  c.segments = {{"extend", 0, 200, {}, {}}, {"retract", 200, 400, {}, {}}};
  return c;
}

TEST(InstrumentPreprocess, BaselineAndContactOfAKnownCurve) {
  const sootfit::io::CurveAnalysis a = sootfit::io::analyse_curve(made_up());
  EXPECT_TRUE(a.problems.empty());
  ASSERT_TRUE(a.baseline.fitted);
  EXPECT_NEAR(a.baseline.offset_N, 1e-10, 1e-16);  // exact up to rounding: the fit range has no contact
  EXPECT_NEAR(a.baseline.slope_N_m, 1e-5, 1e-11);
  ASSERT_TRUE(a.contact.found);
  EXPECT_NEAR(a.contact.height_m, 0.5e-6, 1e-8 + 1e-12);  // within one point of the kink
}

TEST(InstrumentPreprocess, AFlatCurveHasNoContact) {
  const sootfit::io::CurveAnalysis a = sootfit::io::analyse_curve(made_up(0.0));
  ASSERT_FALSE(a.problems.empty());
  EXPECT_NE(a.problems.front().find("no contact"), std::string::npos) << a.problems.front();
}

TEST(InstrumentPreprocess, AClippedDeflectionIsSaturated) {
  InstrumentCurve c = made_up();
  c.signal = c.deflection_m;
  for (double& v : c.signal) v = std::min(v, 2e-8);  // the detector's range ends at 2e-8
  const sootfit::io::CurveAnalysis a = sootfit::io::analyse_curve(c);
  ASSERT_FALSE(a.problems.empty());
  EXPECT_NE(a.problems.front().find("saturated deflection"), std::string::npos) << a.problems.front();
}

TEST(InstrumentPreprocess, SeparationAndBaselineSubtraction) {
  const InstrumentCurve c = made_up();
  const auto s = sootfit::io::separation_m(c, c.height_piezo_m);
  EXPECT_DOUBLE_EQ(s[0], c.height_piezo_m[0] + c.deflection_m[0]);
  const auto m = sootfit::io::to_measured_curve(c, {"separation", true, true});
  ASSERT_EQ(m.segments.size(), 2u);
  EXPECT_EQ(m.axis_column, "separation_m");
  EXPECT_NEAR(m.segments[0].force_N[0], 0.0, 1e-16);  // the baseline is gone
}

}  // namespace
