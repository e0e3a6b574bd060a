#pragma once
// Van der Waals (Hamaker) attraction between equal spheres and between a
// sphere and a plane, with the full geometric formulas and the gap saturated
// at h0 (physics.md section 5).
#include <cmath>

namespace sootfit::dem {

// Potential U(h) of two spheres of radii R1, R2 at surface gap h:
// U = -(A/6) [ 2 R1 R2 / a + 2 R1 R2 / (a + 4 R1 R2) + ln(a / (a + 4 R1 R2)) ],
// a = h^2 + 2 (R1 + R2) h.
double sphere_sphere_potential(double A_J, double R1_m, double R2_m, double h_m);
// Magnitude of the attractive force, dU/dh (positive), N.
double sphere_sphere_attraction(double A_J, double R1_m, double R2_m, double h_m);
// Equal spheres of radius R.
inline double sphere_sphere_potential(double A_J, double R_m, double h_m) {
  return sphere_sphere_potential(A_J, R_m, R_m, h_m);
}
inline double sphere_sphere_attraction(double A_J, double R_m, double h_m) {
  return sphere_sphere_attraction(A_J, R_m, R_m, h_m);
}
// Sphere-plane potential and attraction magnitude at gap h.
double sphere_plane_potential(double A_J, double R_m, double h_m);
double sphere_plane_attraction(double A_J, double R_m, double h_m);

enum class HamakerGeometry { SphereSphere, SpherePlane };

// A Hamaker interaction of one pair kind: constant A, saturation gap h0 (the
// force is constant for h < h0), and a cut-off gap beyond which it is zero.
struct HamakerLaw {
  double A_J = 0.0;
  double h0_m = 1e-9;
  double cutoff_gap_m = 14e-9;
  HamakerGeometry geometry = HamakerGeometry::SphereSphere;
  double partner_radius_m = 0.0;  // sphere-sphere: the other sphere's radius (0: same as the particle)

  bool enabled() const { return A_J > 0.0; }
  // Attraction magnitude at gap h for spheres of radius R (zero beyond the cut-off).
  double attraction(double R_m, double h_m) const;
  // Potential consistent with attraction() inside the cut-off: U(h) for h >= h0,
  // continued linearly below h0.
  double potential(double R_m, double h_m) const;
  // The unsaturated formula of this law's geometry at gap h.
  double unsaturated_attraction(double R_m, double h_m) const;
};

// A HamakerLaw bound to the particle radius, for force loops: the same
// values as HamakerLaw::attraction, with the saturated force below h0
// computed once.
class HamakerForce {
 public:
  HamakerForce(const HamakerLaw& law, double radius_m);
  // Attraction magnitude at gap h, N.
  double operator()(double h_m) const {
    if (h_m >= law_.cutoff_gap_m) return 0.0;
    if (h_m <= law_.h0_m) return saturated_;
    if (plane_) {  // sphere_plane_attraction, inlined
      const double s = h_m * (h_m + 2.0 * radius_);
      return plane_factor_ / (s * s);
    }
    return law_.unsaturated_attraction(radius_, h_m);
  }
  // Sphere-sphere: the attraction divided by the centre distance D, from D^2
  // (so that a pair loop needs neither the distance nor a division by it
  // outside the saturated range). With S = R1 + R2 and d = R1 - R2,
  // a = h^2 + 2 S h = D^2 - S^2 and b = a + 4 R1 R2 = D^2 - d^2, and dU/dh
  // = -(A/6) 2D [1/a - 1/b - 2 R1 R2 (1/a^2 + 1/b^2)]: the same formula as
  // sphere_sphere_attraction with the operations in another order
  // (tests/dem/test_hamaker.cpp holds them together).
  double over_distance(double dist2_m2) const {
    if (dist2_m2 >= cutoff_dist2_) return 0.0;
    if (dist2_m2 <= saturated_dist2_) return saturated_ / std::sqrt(dist2_m2);
    const double a = dist2_m2 - sum2_;
    const double b = dist2_m2 - diff2_;
    const double inv_ab = 1.0 / (a * b);
    const double ia = b * inv_ab, ib = a * inv_ab;
    return minus_a_over_3_ * (ia - ib - p_ * (ia * ia + ib * ib));
  }
  const HamakerLaw& law() const { return law_; }

 private:
  HamakerLaw law_;
  double radius_;
  double saturated_;
  bool plane_;
  double plane_factor_;  // sphere-plane: (2A/3) R^3
  // Sphere-sphere constants of over_distance: (R1 + R2)^2, (R1 - R2)^2,
  // 2 R1 R2, -A/3, and D^2 at h0 and at the cut-off.
  double sum2_ = 0.0, diff2_ = 0.0, p_ = 0.0, minus_a_over_3_ = 0.0;
  double saturated_dist2_ = 0.0, cutoff_dist2_ = 0.0;
};

}  // namespace sootfit::dem
