#pragma once
// Frictional contact after Luding (2008): a linear normal spring-dashpot and
// history springs for sliding, rolling and torsion with static and dynamic
// Coulomb limits. The same law, without Coulomb limits and with the normal
// spring active in tension, is the bonded-contact neck.
//
// This is the only implementation of the contact physics: particle pairs,
// necks, the substrate and the tip all call contact_force().
#include <algorithm>
#include <cmath>

#include "sootfit/dem/particles.hpp"

namespace sootfit::dem {

// One tangential mode (sliding, rolling or torsion). A mode with k == 0 is
// disabled and not computed at all.
struct ContactModeParams {
  double k = 0.0;      // stiffness, N/m
  double gamma = 0.0;  // damping, kg/s
  double mu = 0.0;     // static friction coefficient
  double phi = 1.0;    // dynamic / static friction ratio
  bool enabled() const { return k > 0.0; }
};

struct ContactParams {
  double k_n = 0.0;      // normal stiffness, N/m
  double gamma_n = 0.0;  // normal damping, kg/s
  ContactModeParams sliding, rolling, torsion;
};

// Spring history of one contact (or one bonded neck). Zero for a new contact.
struct ContactHistory {
  Vec3 xi_t = Vec3::Zero();  // sliding spring, m
  Vec3 xi_r = Vec3::Zero();  // rolling spring, m
  double xi_o = 0.0;         // torsion spring: signed twist about n, m
  void reset() { *this = ContactHistory{}; }
};

// Geometry and kinematics of a contact of body i against body j.
struct ContactPoint {
  Vec3 n;                 // unit normal, from j towards i
  double overlap;         // positive when overlapping; negative is a gap (bonded necks in tension)
  double lever_i;         // distance from the centre of i to the contact point
  double lever_j;         // same for j (0 for a wall or tip)
  double lever_roll;      // lever of the rolling torque
  double lever_twist;     // lever of the torsion torque
  Vec3 v_i, v_j, w_i, w_j;
};

// Force on i (force on j is its negative) and the torques on i and j.
struct ContactForce {
  Vec3 force_i = Vec3::Zero();
  Vec3 torque_i = Vec3::Zero();
  Vec3 torque_j = Vec3::Zero();
  double normal_force = 0.0;  // f_n, positive is repulsive
};

// Which tangential modes a contact law evaluates, fixed at compile time so a
// disabled mode costs nothing.
template <bool Sliding, bool Rolling, bool Torsion>
struct Modes {
  static constexpr bool sliding = Sliding;
  static constexpr bool rolling = Rolling;
  static constexpr bool torsion = Torsion;
};

// Calls fn.template operator()<Modes<...>>() with the modes enabled in p.
template <class Fn>
decltype(auto) with_modes(const ContactParams& p, Fn&& fn) {
  const int mask = (p.sliding.enabled() ? 1 : 0) | (p.rolling.enabled() ? 2 : 0) |
                   (p.torsion.enabled() ? 4 : 0);
  switch (mask) {
    case 0: return fn.template operator()<Modes<false, false, false>>();
    case 1: return fn.template operator()<Modes<true, false, false>>();
    case 2: return fn.template operator()<Modes<false, true, false>>();
    case 3: return fn.template operator()<Modes<true, true, false>>();
    case 4: return fn.template operator()<Modes<false, false, true>>();
    case 5: return fn.template operator()<Modes<true, false, true>>();
    case 6: return fn.template operator()<Modes<false, true, true>>();
    default: return fn.template operator()<Modes<true, true, true>>();
  }
}

namespace detail {

// Coulomb limit on a trial force of magnitude |f0|; returns the scale factor
// applied to f0 (1 when sticking).
inline double coulomb_scale(double f0_norm, const ContactModeParams& p, double f_n) {
  const double f_static = p.mu * std::max(f_n, 0.0);
  if (f0_norm <= f_static) return 1.0;
  return p.phi * f_static / f0_norm;
}

// Sliding or rolling history spring: kept in the tangent plane with its
// length, advanced by the relative velocity over hist_dt, then the force.
// The spring is advanced before the force is taken, so that xi(t) is the
// midpoint-rule integral of the velocity, which keeps velocity Verlet second
// order for elastic tangential springs.
template <bool Coulomb>
inline Vec3 vector_spring(Vec3& xi, const Vec3& n, const Vec3& vel, const ContactModeParams& p,
                          double hist_dt, double f_n) {
  const double len2 = xi.squaredNorm();
  if (len2 > 0.0) {
    const double along = xi.dot(n);
    const double proj2 = len2 - along * along;  // |xi - (xi.n) n|^2
    if (proj2 > 0.0) xi = (xi - along * n) * std::sqrt(len2 / proj2);
  }
  xi += vel * hist_dt;
  Vec3 f0 = -p.k * xi - p.gamma * vel;
  if constexpr (Coulomb) {
    const double scale = coulomb_scale(f0.norm(), p, f_n);
    if (scale < 1.0) {
      f0 *= scale;
      xi = -(f0 + p.gamma * vel) / p.k;
    }
  }
  return f0;
}

// Torsion history spring: a signed twist about n (it stays parallel to n).
template <bool Coulomb>
inline double twist_spring(double& xi, double vel, const ContactModeParams& p, double hist_dt,
                           double f_n) {
  xi += vel * hist_dt;
  double f0 = -p.k * xi - p.gamma * vel;
  if constexpr (Coulomb) {
    const double scale = coulomb_scale(std::abs(f0), p, f_n);
    if (scale < 1.0) {
      f0 *= scale;
      xi = -(f0 + p.gamma * vel) / p.k;
    }
  }
  return f0;
}

}  // namespace detail

// The contact law. hist_dt is the time over which the history springs advance
// (the time step; 0 to evaluate without advancing them). Coulomb == false is
// the bonded neck: no friction limit.
template <class M, bool Coulomb>
[[gnu::always_inline]] inline ContactForce contact_force(const ContactParams& p, const ContactPoint& c,
                                                         ContactHistory& h, double hist_dt) {
  ContactForce out;
  const Vec3& n = c.n;
  const double v_n = -(c.v_i - c.v_j).dot(n);
  const double f_n = p.k_n * c.overlap + p.gamma_n * v_n;
  out.normal_force = f_n;
  out.force_i = f_n * n;

  // n x w of both bodies, shared by the sliding and rolling velocities.
  [[maybe_unused]] Vec3 nxw_i, nxw_j;
  if constexpr (M::sliding || M::rolling) {
    nxw_i = n.cross(c.w_i);
    nxw_j = n.cross(c.w_j);
  }
  if constexpr (M::sliding) {
    const Vec3 v_c = c.v_i - c.v_j + c.lever_i * nxw_i + c.lever_j * nxw_j;
    const Vec3 v_t = v_c - v_c.dot(n) * n;
    const Vec3 f_t = detail::vector_spring<Coulomb>(h.xi_t, n, v_t, p.sliding, hist_dt, f_n);
    out.force_i += f_t;
    const Vec3 nxf = n.cross(f_t);
    out.torque_i -= c.lever_i * nxf;
    out.torque_j -= c.lever_j * nxf;
  }
  if constexpr (M::rolling) {
    const Vec3 v_r = -c.lever_roll * (nxw_i - nxw_j);
    const Vec3 f_r = detail::vector_spring<Coulomb>(h.xi_r, n, v_r, p.rolling, hist_dt, f_n);
    const Vec3 t_r = c.lever_roll * n.cross(f_r);
    out.torque_i += t_r;
    out.torque_j -= t_r;
  }
  if constexpr (M::torsion) {
    const double v_o = c.lever_twist * (c.w_i - c.w_j).dot(n);
    const double f_o = detail::twist_spring<Coulomb>(h.xi_o, v_o, p.torsion, hist_dt, f_n);
    const Vec3 t_o = (c.lever_twist * f_o) * n;
    out.torque_i += t_o;
    out.torque_j -= t_o;
  }
  return out;
}

// Runtime-dispatched convenience (tests and rare callers; hot loops dispatch once).
template <bool Coulomb>
ContactForce contact_force(const ContactParams& p, const ContactPoint& c, ContactHistory& h,
                           double hist_dt) {
  return with_modes(p, [&]<class M>() { return contact_force<M, Coulomb>(p, c, h, hist_dt); });
}

// Elastic energy held by the history springs, 1/2 k xi^2 summed over the modes.
inline double history_energy(const ContactParams& p, const ContactHistory& h) {
  return 0.5 * (p.sliding.k * h.xi_t.squaredNorm() + p.rolling.k * h.xi_r.squaredNorm() +
                p.torsion.k * h.xi_o * h.xi_o);
}

// Geometry of two equal spheres: n from j to i, levers R' = R - overlap/2
// for sliding and rolling, R for torsion (physics.md section 2).
inline ContactPoint sphere_pair_contact(const Vec3& d, double dist, double radius, const Vec3& v_i,
                                        const Vec3& v_j, const Vec3& w_i, const Vec3& w_j) {
  const double overlap = 2.0 * radius - dist;
  const double lever = radius - 0.5 * overlap;
  return ContactPoint{d * (1.0 / dist), overlap, lever, lever, lever, radius, v_i, v_j, w_i, w_j};
}

// Geometry of a sphere against a non-rotating surface moving at v_surface:
// n is the surface normal towards the sphere, gap the distance from the
// sphere's surface to it.
inline ContactPoint sphere_surface_contact(const Vec3& n, double gap, double radius,
                                           const Vec3& v_i, const Vec3& w_i,
                                           const Vec3& v_surface) {
  const double lever = radius + gap;  // radius - overlap
  return ContactPoint{n, -gap, lever, 0.0, lever, radius, v_i, v_surface, w_i, Vec3::Zero()};
}

}  // namespace sootfit::dem
