// Tip geometry: closest points, and each tip surface counted once.
#include <gtest/gtest.h>

#include <cmath>

#include "sootfit/afm/tip.hpp"
#include "sootfit/dem/hamaker.hpp"

using namespace sootfit;
using afm::Vec3;

namespace {

constexpr double R = 14e-9;

// A tip interacting by Hamaker only (A = 1e-18 J, h0 = 1 nm), apex at the origin.
afm::TipBody hamaker_tip(const afm::TipGeometry& geometry, std::size_t n_particles) {
  afm::TipParams params;
  params.geometry = geometry;
  params.hamaker = dem::HamakerLaw{1e-18, 1e-9, R, dem::HamakerGeometry::SpherePlane};
  const afm::Protocol still(0.0, afm::LinearProfile{1.0, 0.0, 1.0, 1.0, 0.0});
  return afm::TipBody(params, still, 0.0, 0.0, std::nullopt, n_particles, R);
}

Vec3 outward_normal(const Vec3& a, const Vec3& b, const Vec3& interior) {
  Vec3 n = a.cross(b).normalized();
  return n.dot((a + b) / 3.0 - interior) > 0 ? n : -n;
}

}  // namespace

TEST(Tip, ClosestPointOnTriangleRegions) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  EXPECT_TRUE(afm::closest_point_on_triangle(Vec3(0.2, 0.2, 1), a, b, c).isApprox(Vec3(0.2, 0.2, 0)));  // face
  EXPECT_EQ(afm::closest_point_on_triangle(Vec3(-1, -1, 0), a, b, c), a);                    // vertex
  EXPECT_TRUE(afm::closest_point_on_triangle(Vec3(0.5, -1, 0), a, b, c).isApprox(Vec3(0.5, 0, 0)));  // edge
  EXPECT_TRUE(afm::closest_point_on_triangle(Vec3(1, 1, 0), a, b, c).isApprox(Vec3(0.5, 0.5, 0)));   // hypotenuse
}

// A particle facing the edge between two pyramid faces, at gap h from it:
// the force is the single-plane value (2A/3) R^3 / (h^2 (h + 2R)^2), not
// twice it (summing per face would double-count the seam).
TEST(Tip, PyramidEdgeCountsOneSurface) {
  const afm::TipGeometry pyramid = afm::TipGeometry::published_pyramid(R);
  const Vec3 interior = (pyramid.base_m[0] + pyramid.base_m[1] + pyramid.base_m[2]) / 3.0 * 0.9;
  const Vec3 n0 = outward_normal(pyramid.base_m[0], pyramid.base_m[1], interior);
  const Vec3 n1 = outward_normal(pyramid.base_m[1], pyramid.base_m[2], interior);
  const Vec3 bisector = (n0 + n1).normalized();
  const Vec3 edge_point = 0.5 * pyramid.base_m[1];  // halfway along the edge apex - b1
  for (double h : {1.5e-9, 3e-9, 8e-9}) {
    dem::ParticleState s({edge_point + (R + h) * bisector});
    afm::TipBody tip = hamaker_tip(pyramid, 1);
    tip.add_forces(s, 0.0, {});
    const double expected = dem::sphere_plane_attraction(1e-18, R, h);
    EXPECT_NEAR(s.f[0].norm() / expected, 1.0, 1e-9) << "h = " << h;
    EXPECT_NEAR(s.f[0].normalized().dot(-bisector), 1.0, 1e-9);
    EXPECT_NEAR(tip.force_z_N(), -s.f[0].z(), 1e-24);
  }
}

// Below the apex, the closest point is the apex itself: one surface point.
TEST(Tip, PyramidApexCountsOneSurface) {
  const double h = 2e-9;
  dem::ParticleState s({Vec3(0, 0, -(R + h))});
  afm::TipBody tip = hamaker_tip(afm::TipGeometry::published_pyramid(R), 1);
  tip.add_forces(s, 0.0, {});
  EXPECT_NEAR(s.f[0].z() / dem::sphere_plane_attraction(1e-18, R, h), 1.0, 1e-12);
  EXPECT_NEAR(tip.force_z_N(), -s.f[0].z(), 1e-24);
}

// Sphere tip of radius R_tip: the gap is |x - c| - R_tip - R and the force
// is the sphere-sphere law for unequal radii.
TEST(Tip, SphereTipUsesTheUnequalSphereLaw) {
  const double r_tip = 20e-9, h = 2e-9;
  afm::TipBody tip = hamaker_tip(afm::TipGeometry::sphere(r_tip), 1);
  dem::ParticleState s({Vec3(0.3 * R, 0, 0)});
  // put the particle at gap h below-left of the tip centre (0, 0, r_tip)
  const Vec3 dir = Vec3(0.6, 0.0, -0.8);
  s.x[0] = Vec3(0, 0, r_tip) + (r_tip + R + h) * dir;
  tip.add_forces(s, 0.0, {});
  EXPECT_NEAR(s.f[0].norm() / dem::sphere_sphere_attraction(1e-18, R, r_tip, h), 1.0, 1e-12);
  EXPECT_NEAR(s.f[0].normalized().dot(-dir), 1.0, 1e-12);
  // Derjaguin limit for small gaps: A R_eff / (6 h^2), R_eff = R R_tip / (R + R_tip)
  const double h_small = 1e-11, r_eff = R * r_tip / (R + r_tip);
  EXPECT_NEAR(dem::sphere_sphere_attraction(1e-18, R, r_tip, h_small) / (1e-18 * r_eff / (6 * h_small * h_small)),
              1.0, 0.01);
}

// The pyramid tip skips a particle whose centre lies farther from one of
// its face planes than R plus the Hamaker cut-off (a lower bound of its
// distance to the faces): the skip must change no force. On a grid of
// 21^3 centres 6 nm apart around the apex (inside, beside and below the
// pyramid, near the cut-off), each particle's force is the one the closest
// point on the faces gives: the Hamaker law at that gap along the normal,
// zero beyond the cut-off (R = 14 nm here).
TEST(Tip, PyramidFacePlaneSkipChangesNoForce) {
  const afm::TipGeometry pyramid = afm::TipGeometry::published_pyramid(R);
  const dem::HamakerLaw law{1e-18, 1e-9, R, dem::HamakerGeometry::SpherePlane};
  const dem::HamakerForce hamaker(law, R);
  int interacting = 0, skipped = 0;
  for (int ix = -10; ix <= 10; ++ix) {
    for (int iy = -10; iy <= 10; ++iy) {
      for (int iz = -10; iz <= 10; ++iz) {
        const Vec3 x(6e-9 * ix, 6e-9 * iy, 6e-9 * iz);
        const afm::SurfacePoint sp = afm::closest_surface_point(pyramid, Vec3::Zero(), x);
        const double gap = sp.distance - R;
        if (gap < 0.0) continue;  // overlapping the tip: not a state a run reaches
        dem::ParticleState s({x});
        afm::TipBody tip = hamaker_tip(pyramid, 1);
        tip.add_forces(s, 0.0, {});
        const Vec3 expected = -hamaker(gap) * sp.normal;
        ASSERT_TRUE((s.f[0] - expected).norm() <= 1e-12 * expected.norm()) << x.transpose() << " gap " << gap;
        (gap < law.cutoff_gap_m ? interacting : skipped) += 1;
      }
    }
  }
  EXPECT_GT(interacting, 100);  // the grid reaches into the range of the force
  EXPECT_GT(skipped, 1000);
}
