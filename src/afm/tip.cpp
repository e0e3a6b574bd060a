#include "sootfit/afm/tip.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sootfit::afm {

TipGeometry TipGeometry::sphere(double radius_m) {
  TipGeometry t;
  t.shape = TipShape::Sphere;
  t.radius_m = radius_m;
  return t;
}

TipGeometry TipGeometry::published_pyramid(double s) {
  TipGeometry t;
  t.shape = TipShape::Pyramid;
  t.base_m = {Vec3(-6 * s, -3 * s, 5 * s), Vec3(6 * s, -3 * s, 5 * s), Vec3(0, 6 * s, 5 * s)};
  return t;
}

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

SurfacePoint closest_surface_point(const TipGeometry& tip, const Vec3& apex, const Vec3& x) {
  if (tip.shape == TipShape::Sphere) {
    const Vec3 d = x - (apex + Vec3(0, 0, tip.radius_m));
    const double dist = d.norm();
    return {d / dist, dist - tip.radius_m};
  }
  // The three lateral faces; the nearest one wins, so a particle near an edge
  // or the apex interacts with one surface point only.
  double best = std::numeric_limits<double>::infinity();
  Vec3 nearest = apex;
  for (int f = 0; f < 3; ++f) {
    const Vec3 q = closest_point_on_triangle(x, apex, apex + tip.base_m[f], apex + tip.base_m[(f + 1) % 3]);
    const double d2 = (x - q).squaredNorm();
    if (d2 < best) {
      best = d2;
      nearest = q;
    }
  }
  const double dist = std::sqrt(best);
  return {(x - nearest) / dist, dist};
}

bool inside_tip(const TipGeometry& tip, const Vec3& apex, const Vec3& x) {
  if (tip.shape == TipShape::Sphere) return (x - (apex + Vec3(0, 0, tip.radius_m))).norm() < tip.radius_m;
  // The tetrahedron apex, b0, b1, b2: x is inside when it lies on the centroid's side of all four faces.
  const std::array<Vec3, 4> v{apex, apex + tip.base_m[0], apex + tip.base_m[1], apex + tip.base_m[2]};
  const Vec3 centroid = 0.25 * (v[0] + v[1] + v[2] + v[3]);
  for (int f = 0; f < 4; ++f) {
    const Vec3& a = v[(f + 1) % 4];
    const Vec3 normal = (v[(f + 2) % 4] - a).cross(v[(f + 3) % 4] - a);
    if (normal.dot(x - a) * normal.dot(centroid - a) <= 0.0) return false;
  }
  return true;
}

TipBody::TipBody(const TipParams& params, const Protocol& protocol, double x_m, double y_m,
                 std::optional<CoupledCantilever> cantilever, std::size_t n_particles, double radius_m)
    : params_(params),
      protocol_(protocol),
      cantilever_(cantilever),
      radius_(radius_m),
      base_z_(protocol.z(0.0)),
      apex_(x_m, y_m, protocol.z(0.0)),
      contacts_(n_particles) {
  if (params_.hamaker) {
    const bool sphere = params_.geometry.shape == TipShape::Sphere;
    params_.hamaker->geometry = sphere ? dem::HamakerGeometry::SphereSphere : dem::HamakerGeometry::SpherePlane;
    params_.hamaker->partner_radius_m = sphere ? params_.geometry.radius_m : 0.0;
    hamaker_.emplace(*params_.hamaker, radius_m);
  }
  double size = params_.geometry.radius_m * 2.0;
  for (const Vec3& b : params_.geometry.base_m) size = std::max(size, b.norm());
  reach_ = size + radius_m + (params_.hamaker ? params_.hamaker->cutoff_gap_m : 0.0);
  interaction_gap_m_ = params_.hamaker ? params_.hamaker->cutoff_gap_m : 0.0;
  if (params_.geometry.shape == TipShape::Pyramid) {
    const auto& b = params_.geometry.base_m;
    const Vec3 inside = 0.25 * (b[0] + b[1] + b[2]);  // the tetrahedron's centroid, from the apex
    for (int f = 0; f < 3; ++f) {
      Vec3 n = b[f].cross(b[(f + 1) % 3]).normalized();
      if (n.dot(inside) > 0.0) n = -n;
      face_normals_[f] = n;
    }
    face_planes_ = true;
  }
}

double TipBody::velocity_z() const {
  return protocol_.v(time_) + (cantilever_ ? deflection_rate_ : 0.0);
}

void TipBody::add_forces(dem::ParticleState& state, double hist_dt, const dem::ForceScope& scope) {
  if (!scope.covers_moving_body()) return;  // the tip moves: all its terms are in the active part
  const dem::ContactParams none{};
  force_z_ = 0.0;
  dem::with_modes(params_.contact ? *params_.contact : none, [&]<class M>() {
    if (params_.contact && params_.hamaker) loop<true, M, true>(state, hist_dt);
    else if (params_.contact) loop<true, M, false>(state, hist_dt);
    else if (params_.hamaker) loop<false, M, true>(state, hist_dt);
  });
}

template <bool kContact, class M, bool kHamaker>
void TipBody::loop(dem::ParticleState& s, double hist_dt) {
  const Vec3 v_tip(0, 0, velocity_z());
  const double reach2 = reach_ * reach_;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Vec3 d = s.x[i] - apex_;
    if (d.squaredNorm() > reach2 ||
        (face_planes_ && std::max({face_normals_[0].dot(d), face_normals_[1].dot(d), face_normals_[2].dot(d)}) - radius_ >=
                             interaction_gap_m_)) {
      if constexpr (kContact) contacts_.release(i);
      continue;
    }
    const SurfacePoint sp = closest_surface_point(params_.geometry, apex_, s.x[i]);
    const double gap = sp.distance - radius_;
    Vec3 f = Vec3::Zero();
    if constexpr (kContact) f = contacts_.force<M>(i, *params_.contact, {sp.normal, gap, v_tip}, radius_, s, hist_dt);
    if constexpr (kHamaker) f -= (*hamaker_)(gap) * sp.normal;
    s.f[i] += f;
    force_z_ -= f.z();
  }
}

double TipBody::potential_energy(const dem::ParticleState& s) const {
  double e = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double gap = closest_surface_point(params_.geometry, apex_, s.x[i]).distance - radius_;
    if (params_.contact) e += contacts_.energy(i, *params_.contact, gap);
    if (params_.hamaker) e += params_.hamaker->potential(radius_, gap);
  }
  if (cantilever_) e += 0.5 * cantilever_->k_c_N_m * deflection_ * deflection_;
  return e;
}

std::vector<std::size_t> TipBody::touching(const dem::ParticleState& s) const {
  std::vector<std::size_t> out;
  const double reach2 = reach_ * reach_;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if ((s.x[i] - apex_).squaredNorm() > reach2) continue;
    if (closest_surface_point(params_.geometry, apex_, s.x[i]).distance < radius_) out.push_back(i);
  }
  return out;
}

std::optional<dem::FreeCoordinate> TipBody::free_coordinate() {
  if (!cantilever_) return std::nullopt;
  const CoupledCantilever& c = *cantilever_;
  return dem::FreeCoordinate{&deflection_rate_, force_z_ - c.k_c_N_m * deflection_ - c.gamma_kg_s * deflection_rate_};
}

bool TipBody::acts_on(const Vec3& x, const Vec3& apex) const {
  if ((x - apex).squaredNorm() > reach_ * reach_) return false;
  const double cutoff = params_.hamaker ? params_.hamaker->cutoff_gap_m : 0.0;
  return closest_surface_point(params_.geometry, apex, x).distance - radius_ < cutoff;
}

bool TipBody::acts_on_any(const dem::ParticleState& s, const Vec3& apex) const {
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (acts_on(s.x[i], apex)) return true;
  }
  return false;
}

std::vector<std::size_t> TipBody::acted_on(const dem::ParticleState& s) const {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (acts_on(s.x[i], apex_)) out.push_back(i);
  }
  return out;
}

void TipBody::shift_on_cantilever(double dz_m) {
  deflection_ += dz_m;
  deflection_rate_ = 0.0;
  apex_.z() = base_z_ + deflection_;
}

void TipBody::put_at_rest() {
  deflection_ = 0.0;
  deflection_rate_ = 0.0;
  apex_.z() = base_z_;
}

bool TipBody::settle_if_free(const dem::ParticleState& s) {
  if (!cantilever_ || force_z_ != 0.0 || deflection_ == 0.0) return false;
  // Points along the way at most R apart (so no particle slips between two), the rest position included.
  const int checks = static_cast<int>(std::min(1e6, std::ceil(std::abs(deflection_) / radius_))) + 1;
  for (int k = 1; k <= checks; ++k) {
    const Vec3 apex(apex_.x(), apex_.y(), base_z_ + deflection_ * (1.0 - static_cast<double>(k) / checks));
    if (acts_on_any(s, apex)) return false;
  }
  put_at_rest();
  return true;
}

void TipBody::hold_base_at(double z_m) {
  protocol_ = Protocol::held_at(z_m);
  if (cantilever_) deflection_ = apex_.z() - z_m;
  base_z_ = z_m;
  apex_.z() = base_z_ + deflection_;
}

void TipBody::freeze(bool frozen) {
  frozen_ = frozen;
  if (frozen) deflection_rate_ = 0.0;
}

void TipBody::kick(double half_dt) {
  if (!cantilever_ || frozen_) return;
  const CoupledCantilever& c = *cantilever_;
  const double force = force_z_ - c.k_c_N_m * deflection_ - c.gamma_kg_s * deflection_rate_;
  deflection_rate_ += half_dt * force / c.mass_kg;
}

void TipBody::drift(double t_next, double dt) {
  time_ = t_next;
  base_z_ = protocol_.z(t_next);
  if (cantilever_) deflection_ += dt * deflection_rate_;
  apex_.z() = base_z_ + deflection_;
}

}  // namespace sootfit::afm
