#include "sootfit/dem/hamaker.hpp"

#include <algorithm>
#include <cmath>

namespace sootfit::dem {

double sphere_sphere_potential(double A, double R1, double R2, double h) {
  const double a = h * h + 2.0 * (R1 + R2) * h;
  const double b = a + 4.0 * R1 * R2;
  const double p = 2.0 * R1 * R2;
  return -(A / 6.0) * (p / a + p / b + std::log(a / b));
}

double sphere_sphere_attraction(double A, double R1, double R2, double h) {
  const double a = h * h + 2.0 * (R1 + R2) * h;
  const double b = a + 4.0 * R1 * R2;
  const double da = 2.0 * h + 2.0 * (R1 + R2);  // d/dh of both a and b
  const double p = 2.0 * R1 * R2;
  const double ia = 1.0 / a, ib = 1.0 / b;
  // d/dh of the bracket: -p da/a^2 - p da/b^2 + da/a - da/b
  const double dbracket = da * (ia - ib - p * (ia * ia + ib * ib));
  return -(A / 6.0) * dbracket;
}

// U(h) = -(A/6) [ R/h + R/(h+2R) + ln( h/(h+2R) ) ]
double sphere_plane_potential(double A, double R, double h) {
  return -(A / 6.0) * (R / h + R / (h + 2.0 * R) + std::log(h / (h + 2.0 * R)));
}

// F = (2A/3) R^3 / (h^2 (h+2R)^2)
double sphere_plane_attraction(double A, double R, double h) {
  const double s = h * (h + 2.0 * R);
  return (2.0 * A / 3.0) * R * R * R / (s * s);
}

namespace {

double raw_attraction(const HamakerLaw& law, double R, double h) {
  if (law.geometry == HamakerGeometry::SpherePlane) return sphere_plane_attraction(law.A_J, R, h);
  return sphere_sphere_attraction(law.A_J, R, law.partner_radius_m > 0.0 ? law.partner_radius_m : R, h);
}

double raw_potential(const HamakerLaw& law, double R, double h) {
  if (law.geometry == HamakerGeometry::SpherePlane) return sphere_plane_potential(law.A_J, R, h);
  return sphere_sphere_potential(law.A_J, R, law.partner_radius_m > 0.0 ? law.partner_radius_m : R, h);
}

}  // namespace

HamakerForce::HamakerForce(const HamakerLaw& law, double radius_m)
    : law_(law),
      radius_(radius_m),
      saturated_(law.unsaturated_attraction(radius_m, law.h0_m)),
      plane_(law.geometry == HamakerGeometry::SpherePlane),
      plane_factor_((2.0 * law.A_J / 3.0) * radius_m * radius_m * radius_m) {
  const double R1 = radius_m;
  const double R2 = law.partner_radius_m > 0.0 ? law.partner_radius_m : radius_m;
  sum2_ = (R1 + R2) * (R1 + R2);
  diff2_ = (R1 - R2) * (R1 - R2);
  p_ = 2.0 * R1 * R2;
  minus_a_over_3_ = -law.A_J / 3.0;
  saturated_dist2_ = (R1 + R2 + law.h0_m) * (R1 + R2 + law.h0_m);
  cutoff_dist2_ = (R1 + R2 + law.cutoff_gap_m) * (R1 + R2 + law.cutoff_gap_m);
}

double HamakerLaw::unsaturated_attraction(double R, double h) const { return raw_attraction(*this, R, h); }

double HamakerLaw::attraction(double R, double h) const {
  if (h >= cutoff_gap_m) return 0.0;
  return raw_attraction(*this, R, std::max(h, h0_m));
}

double HamakerLaw::potential(double R, double h) const {
  if (h >= cutoff_gap_m) return 0.0;
  if (h >= h0_m) return raw_potential(*this, R, h);
  return raw_potential(*this, R, h0_m) - raw_attraction(*this, R, h0_m) * (h0_m - h);
}

}  // namespace sootfit::dem
