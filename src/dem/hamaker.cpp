#include "sootfit/dem/hamaker.hpp"

#include <algorithm>
#include <cmath>

namespace sootfit::dem {

// U(h) = -(A/6) [ 2R^2/(h(4R+h)) + 2R^2/(2R+h)^2 + ln( h(4R+h)/(2R+h)^2 ) ]
double sphere_sphere_potential(double A, double R, double h) {
  const double a = h * (4.0 * R + h);
  const double b = 2.0 * R + h;
  return -(A / 6.0) * (2.0 * R * R / a + 2.0 * R * R / (b * b) + std::log(a / (b * b)));
}

double sphere_sphere_attraction(double A, double R, double h) {
  const double a = h * (4.0 * R + h);
  const double da = 4.0 * R + 2.0 * h;
  const double b = 2.0 * R + h;
  const double dU_bracket =
      -2.0 * R * R * da / (a * a) - 4.0 * R * R / (b * b * b) + da / a - 2.0 / b;
  return (A / 6.0) * -dU_bracket;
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

double HamakerLaw::attraction(double R, double h) const {
  if (h >= cutoff_gap_m) return 0.0;
  const double he = std::max(h, h0_m);
  return geometry == HamakerGeometry::SphereSphere ? sphere_sphere_attraction(A_J, R, he)
                                                   : sphere_plane_attraction(A_J, R, he);
}

double HamakerLaw::potential(double R, double h) const {
  if (h >= cutoff_gap_m) return 0.0;
  const bool pair = geometry == HamakerGeometry::SphereSphere;
  if (h >= h0_m) return pair ? sphere_sphere_potential(A_J, R, h) : sphere_plane_potential(A_J, R, h);
  const double u0 = pair ? sphere_sphere_potential(A_J, R, h0_m) : sphere_plane_potential(A_J, R, h0_m);
  return u0 - attraction(R, h0_m) * (h0_m - h);
}

}  // namespace sootfit::dem
