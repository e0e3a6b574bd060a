// Hamaker attraction: formulas, saturation and the numbers of physics.md section 10.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "reference_sets.hpp"
#include "sootfit/dem/hamaker.hpp"

using namespace sootfit;

namespace {

constexpr double kR = test::kRadius;  // 14 nm
constexpr double kA = 1e-19;          // J, set A
constexpr double kH0 = 1e-9;          // m, set A

// 25 gaps spread log-uniformly from h0 = 1 nm to 2R = 28 nm.
std::vector<double> log_uniform_gaps() {
  std::vector<double> h;
  const int n = 25;
  for (int k = 0; k < n; ++k) h.push_back(kH0 * std::pow(2.0 * kR / kH0, k / double(n - 1)));
  return h;
}

// Central difference dU/dh with a relative step 1e-5: the truncation error is
// ~ (1e-5)^2 = 1e-10 relative, the round-off ~ eps |U| / (1e-5 h |U'|) <~ 1e-9
// even at h = 2R where the bracket of U cancels to ~1/150 of its terms.
template <class U>
double central_difference(U potential, double h) {
  const double s = 1e-5 * h;
  return (potential(h + s) - potential(h - s)) / (2.0 * s);
}

}  // namespace

TEST(Hamaker, SphereSphereAttractionIsTheDerivativeOfThePotential) {
  // Expected: F(h) = dU/dh (physics.md section 5), to 1e-6 relative.
  for (double h : log_uniform_gaps()) {
    const double dU = central_difference([](double g) { return dem::sphere_sphere_potential(kA, kR, g); }, h);
    const double F = dem::sphere_sphere_attraction(kA, kR, h);
    EXPECT_GT(F, 0.0) << "h = " << h;
    EXPECT_NEAR(F / dU, 1.0, 1e-6) << "h = " << h;
  }
}

TEST(Hamaker, SpherePlaneAttractionIsTheDerivativeOfThePotential) {
  // Expected: F(h) = dU/dh for the sphere-plane pair (physics.md section 5), to 1e-6 relative.
  for (double h : log_uniform_gaps()) {
    const double dU = central_difference([](double g) { return dem::sphere_plane_potential(kA, kR, g); }, h);
    const double F = dem::sphere_plane_attraction(kA, kR, h);
    EXPECT_GT(F, 0.0) << "h = " << h;
    EXPECT_NEAR(F / dU, 1.0, 1e-6) << "h = " << h;
  }
}

TEST(Hamaker, PullOffForceOfTouchingSpheres) {
  // Expected: 0.101 nN = 1.01e-10 N within 1 % (physics.md section 10): the
  // law at gap 0 saturates to h0 = 1 nm.
  const dem::HamakerLaw law = test::set_a_hamaker();
  const double F = law.attraction(kR, 0.0);
  std::printf("[ measured ] pull-off force at contact: %.6e N\n", F);
  EXPECT_NEAR(F / 1.01e-10, 1.0, 0.01);
  // Expected: the Derjaguin limit A R / (12 h^2) at h = 0.01 nm << R, within
  // 1 % (physics.md section 5; the correction is O(h/R) ~ 1e-3).
  const double h = 1e-11;
  EXPECT_NEAR(dem::sphere_sphere_attraction(kA, kR, h) / (kA * kR / (12.0 * h * h)), 1.0, 0.01);
}

TEST(Hamaker, SpherePlaneForceAtH0) {
  // Expected: 0.22 nN (A = 1e-19 J) and 2.2 nN (A = 1e-18 J) (physics.md
  // section 10). The formula (2A/3) R^3 / (h0^2 (h0 + 2R)^2) gives
  // (2/3) 2744 / 841 = 2.1752 in these units, 1.1 % below 2.2: the reference
  // is quoted to two digits, so it is checked to half a unit of its last digit
  // (+-0.005 nN and +-0.05 nN, 2.3 %), and the exact closed form to 1e-12.
  for (double A : {1e-19, 1e-18}) {
    dem::HamakerLaw law{A, kH0, kR, dem::HamakerGeometry::SpherePlane};
    const double F = law.attraction(kR, 0.0);
    const double reference = A == 1e-19 ? 2.2e-10 : 2.2e-9;
    std::printf("[ measured ] sphere-plane force at h0, A = %g J: %.6e N\n", A, F);
    EXPECT_NEAR(F, reference, 0.05 * reference / 2.2);
    // R^3 / (h0^2 (h0 + 2R)^2) = 2744e-27 / (1e-18 * 841e-18) m^-1.
    const double closed_form = (2.0 * A / 3.0) * (2744.0 / 841.0) * 1e9;
    EXPECT_NEAR(F / closed_form, 1.0, 1e-12);
  }
}

TEST(Hamaker, WellDepthAtH0) {
  // Expected: U(h0) = -7.75e-20 J within 1 % (physics.md section 10).
  const double U = test::set_a_hamaker().potential(kR, kH0);
  std::printf("[ measured ] well depth U(h0): %.6e J\n", U);
  EXPECT_NEAR(U / -7.75e-20, 1.0, 0.01);
}

TEST(Hamaker, SaturationBelowH0AndCutOff) {
  const dem::HamakerLaw law = test::set_a_hamaker();
  // Expected: the force is constant below h0 (h_eff = max(h, h0), physics.md section 5), exactly.
  EXPECT_EQ(law.attraction(kR, 0.5e-9), law.attraction(kR, kH0));
  EXPECT_EQ(law.attraction(kR, -0.3e-9), law.attraction(kR, kH0));  // overlapping pair
  const double F0 = law.attraction(kR, kH0);

  // Expected: the potential is continuous at h0 (to 1e-8 of U(h0) for a gap 1e-9 h0 below it)...
  const double U0 = law.potential(kR, kH0);
  EXPECT_NEAR(law.potential(kR, kH0 * (1.0 - 1e-9)), U0, 1e-8 * std::abs(U0));
  // ...and its slope below h0 is the saturated force (linear continuation), to 1e-9.
  const double slope = (law.potential(kR, 0.5e-9) - law.potential(kR, 0.2e-9)) / 0.3e-9;
  EXPECT_NEAR(slope / F0, 1.0, 1e-9);
  const double slope_into_overlap = (law.potential(kR, 0.0) - law.potential(kR, -0.5e-9)) / 0.5e-9;
  EXPECT_NEAR(slope_into_overlap / F0, 1.0, 1e-9);

  // Expected: zero at and beyond the cut-off gap (14 nm), positive just inside it.
  EXPECT_GT(law.attraction(kR, law.cutoff_gap_m * (1.0 - 1e-12)), 0.0);
  EXPECT_EQ(law.attraction(kR, law.cutoff_gap_m), 0.0);
  EXPECT_EQ(law.attraction(kR, 2.0 * law.cutoff_gap_m), 0.0);
  EXPECT_EQ(law.potential(kR, law.cutoff_gap_m), 0.0);
}

// Issue 18: the pair loop takes the sphere-sphere force from the squared
// centre distance D^2 (HamakerForce::over_distance, no sqrt and one
// division). Expected: F(h)/D of the full formula (sphere_sphere_attraction)
// within 1e-12 relative (required: 1e-6) at 20 001 gaps from h0 to the
// cut-off, both ends included and the gaps packed towards them; the
// saturated force / D below h0 and exactly zero at and beyond the cut-off.
// Equal spheres (set A, and h0 = 0.1 nm) and spheres of 14 and 40 nm.
TEST(Hamaker, ForceOverDistanceMatchesTheFullFormula) {
  struct Case {
    dem::HamakerLaw law;
    double R1_m;
  };
  dem::HamakerLaw small_h0 = test::set_a_hamaker();
  small_h0.h0_m = 0.1e-9;
  dem::HamakerLaw unequal = test::set_a_hamaker();
  unequal.partner_radius_m = 40e-9;
  for (const Case& c : {Case{test::set_a_hamaker(), kR}, Case{small_h0, kR}, Case{unequal, kR}}) {
    const dem::HamakerForce force(c.law, c.R1_m);
    const double R2 = c.law.partner_radius_m > 0.0 ? c.law.partner_radius_m : c.R1_m;
    const double S = c.R1_m + R2;
    const double h0 = c.law.h0_m, cut = c.law.cutoff_gap_m;
    double worst = 0.0;
    const int n = 20000;
    for (int k = 0; k <= n; ++k) {
      const double t = 0.5 - 0.5 * std::cos(std::numbers::pi * k / n);  // dense near both ends
      const double h = k == n ? cut * (1.0 - 1e-15) : h0 + (cut - h0) * t;
      const double D = S + h;
      const double want = dem::sphere_sphere_attraction(c.law.A_J, c.R1_m, R2, h) / D;
      worst = std::max(worst, std::abs(force.over_distance(D * D) / want - 1.0));
    }
    std::printf("[ measured ] largest relative difference F/D, h0 = %g m, R2 = %g m: %.2e\n", h0, R2, worst);
    EXPECT_LE(worst, 1e-12);
    const double saturated = dem::sphere_sphere_attraction(c.law.A_J, c.R1_m, R2, h0);
    for (double h : {0.5 * h0, 0.0, -0.3e-9}) {
      EXPECT_NEAR(force.over_distance((S + h) * (S + h)) * (S + h) / saturated, 1.0, 1e-14) << h;
    }
    EXPECT_EQ(force.over_distance((S + cut) * (S + cut)), 0.0);
    EXPECT_EQ(force.over_distance((S + 2 * cut) * (S + 2 * cut)), 0.0);
  }
}
