#include "sootfit/dem/neck_models.hpp"

#include <cmath>

namespace sootfit::dem {

namespace {

// A unit vector perpendicular to n, chosen deterministically.
Vec3 perpendicular(const Vec3& n) {
  const Vec3 axis = std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return n.cross(axis).normalized();
}

}  // namespace

ConnectorSpringNecks::ConnectorSpringNecks(double k_N_m, double gamma_kg_s, std::vector<Neck> necks,
                                           const ParticleState& s, double radius_m, NeckRestLength rest)
    : NeckModel(std::move(necks), s, radius_m, rest), k_(k_N_m), gamma_(gamma_kg_s) {
  anchors_.reserve(necks_.size());
  for (std::size_t k = 0; k < necks_.size(); ++k) {
    const Neck& neck = necks_[k];
    const Vec3 n = (s.x[neck.i] - s.x[neck.j]).normalized();  // from j to i
    const double centre_m = 0.5 * rest_m_[k];  // R with Touching: the contact point
    const Vec3 e1 = perpendicular(n);
    const Vec3 e2 = n.cross(e1);
    const std::array<Vec3, kSprings> sides{Vec3::Zero(), e1, -e1, e2, -e2};
    const Eigen::Matrix3d to_body_i = s.q[neck.i].conjugate().toRotationMatrix();
    const Eigen::Matrix3d to_body_j = s.q[neck.j].conjugate().toRotationMatrix();
    Anchors a;
    for (int p = 0; p < kSprings; ++p) {
      const Vec3 offset_i = p == 0 ? Vec3(-centre_m * n) : Vec3(radius_m * sides[p]);
      const Vec3 offset_j = p == 0 ? Vec3(centre_m * n) : Vec3(radius_m * sides[p]);
      a.on_i[p] = to_body_i * offset_i;
      a.on_j[p] = to_body_j * offset_j;
    }
    anchors_.push_back(a);
  }
}

double ConnectorSpringNecks::spring_energy(std::size_t k, int spring, const Vec3& d) const {
  if (spring == 0) return 0.5 * k_ * d.squaredNorm();
  const double stretch = d.norm() - rest_m_[k];
  return 0.5 * k_ * stretch * stretch;
}

void ConnectorSpringNecks::add_forces(ParticleState& s, double /*hist_dt*/, const ForceScope& scope) {
  for (std::size_t k = 0; k < necks_.size(); ++k) {
    const int i = necks_[k].i;
    const int j = necks_[k].j;
    if (!scope.covers(static_cast<std::size_t>(i), static_cast<std::size_t>(j))) continue;
    const Eigen::Matrix3d rot_i = s.q[i].toRotationMatrix();
    const Eigen::Matrix3d rot_j = s.q[j].toRotationMatrix();
    double energy = 0.0;
    for (int p = 0; p < kSprings; ++p) {
      const Vec3 r_i = rot_i * anchors_[k].on_i[p];
      const Vec3 r_j = rot_j * anchors_[k].on_j[p];
      const Vec3 d = (s.x[i] + r_i) - (s.x[j] + r_j);
      const Vec3 v_rel = (s.v[i] + s.w[i].cross(r_i)) - (s.v[j] + s.w[j].cross(r_j));
      // Every dashpot acts along its spring, so the force pair is central and
      // conserves angular momentum (a centre dashpot on the full relative
      // velocity would not: its end points are apart by d).
      const double len = d.norm();
      Vec3 f = p == 0 ? Vec3(-k_ * d) : Vec3(-k_ * (len - rest_m_[k]) * (d / len));
      if (gamma_ > 0.0 && len > 0.0) {
        const Vec3 u = d / len;
        f -= gamma_ * v_rel.dot(u) * u;
      }
      energy += spring_energy(k, p, d);
      s.f[i] += f;
      s.f[j] -= f;
      s.tau[i] += r_i.cross(f);
      s.tau[j] -= r_j.cross(f);
    }
    energy_[k] = energy;
  }
}

double ConnectorSpringNecks::neck_energy_J(std::size_t k, const ParticleState& s) const {
  const int i = necks_[k].i;
  const int j = necks_[k].j;
  double e = 0.0;
  for (int p = 0; p < kSprings; ++p) {
    const Vec3 d = (s.x[i] + s.q[i] * anchors_[k].on_i[p]) - (s.x[j] + s.q[j] * anchors_[k].on_j[p]);
    e += spring_energy(k, p, d);
  }
  return e;
}

double ConnectorSpringNecks::potential_energy(const ParticleState& s) const {
  double e = 0.0;
  for (std::size_t k = 0; k < necks_.size(); ++k) e += neck_energy_J(k, s);
  return e;
}

void ConnectorSpringNecks::erase_model_data(std::size_t k) {
  anchors_.erase(anchors_.begin() + static_cast<std::ptrdiff_t>(k));
}

}  // namespace sootfit::dem
