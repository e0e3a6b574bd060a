#include <cmath>

#include "sootfit/dem/neck_models.hpp"

namespace sootfit::dem {

namespace {

// A vector of plain doubles for the compute loop: the compiler keeps its
// components in registers (Eigen's temporaries go through memory there,
// which stops the loop from vectorising).
struct V3 {
  double x, y, z;
};
inline V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
inline double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }

// Raw views of a Vec3Array's columns for the compute loop.
struct Columns {
  double* x;
  double* y;
  double* z;
  V3 at(std::size_t k) const { return {x[k], y[k], z[k]}; }
  void put(std::size_t k, V3 v) const {
    x[k] = v.x;
    y[k] = v.y;
    z[k] = v.z;
  }
};
Columns columns(Vec3Array& a) { return {a.x.data(), a.y.data(), a.z.data()}; }

// A history spring turned into the plane normal to n with its length kept
// (detail::vector_spring of contact_law.hpp), written without branches so
// that the force loop vectorises: when it is not turned, xi - 0 n times 1.
inline V3 turned_into_plane(V3 xi, V3 n) {
  const double len2 = dot(xi, xi);
  const double along = dot(xi, n);
  const double proj2 = len2 - along * along;  // |xi - (xi.n) n|^2
  const bool turn = proj2 > 0.0;
  const double scale = std::sqrt(len2 / proj2);  // not a number when !turn, and then unused
  return (turn ? scale : 1.0) * (xi - (turn ? along : 0.0) * n);
}

// The arrays one compute pass works on, neck m at index m of each: every
// neck (the members themselves) or a subset's compact copy.
struct NeckColumns {
  Columns d, dv, w_sum, w_diff;  // gathered relative motion
  Columns xi_t, xi_r;            // history springs, updated in place
  double* xi_o;
  const double* rest;
  Columns force_i, torque_i, torque_j;  // results
  std::size_t count;
};

// contact_force<M, false> of contact_law.hpp for the geometry of
// sphere_pair_contact, with the normal spring about the rest length, in a
// form that saves work (tests/dem/test_neck_kernel.cpp holds it to that
// law): one normalisation of d, n x (w_i + w_j) and n x (w_i - w_j) instead
// of n x w for each body, v_c.n taken as (v_i - v_j).n (n x w is normal to
// n), and both levers R' = R - overlap/2 = |d|/2.
template <class M>
void neck_kernel(const ContactParams& p, double R, const NeckColumns& c, double hist_dt) {
  const Columns d_k = c.d, dv_k = c.dv, w_sum_k = c.w_sum, w_diff_k = c.w_diff;
  const Columns xi_t_k = c.xi_t, xi_r_k = c.xi_r;
  const Columns f_k = c.force_i, t_i_k = c.torque_i, t_j_k = c.torque_j;
  double* xi_o_k = c.xi_o;
  const double* rest_k = c.rest;
  const std::size_t n_necks = c.count;
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC ivdep  // the arrays do not overlap: no run-time alias checks needed to vectorise
#endif
  for (std::size_t k = 0; k < n_necks; ++k) {
    const V3 d = d_k.at(k);
    const double dist = std::sqrt(dot(d, d));
    const V3 n = (1.0 / dist) * d;
    const double lever = 0.5 * dist;
    const V3 dv = dv_k.at(k);
    const double dv_n = dot(dv, n);  // -v_n
    V3 f = (p.k_n * (rest_k[k] - dist) - p.gamma_n * dv_n) * n;
    V3 t_both{0.0, 0.0, 0.0};  // torque on i and on j
    V3 t_pair{0.0, 0.0, 0.0};  // torque on i, its negative on j
    if constexpr (M::sliding) {
      const V3 v_t = dv - dv_n * n + lever * cross(n, w_sum_k.at(k));
      const V3 xi_t = turned_into_plane(xi_t_k.at(k), n) + hist_dt * v_t;
      xi_t_k.put(k, xi_t);
      const V3 f_t = (-p.sliding.k) * xi_t - p.sliding.gamma * v_t;
      f = f + f_t;
      t_both = (-lever) * cross(n, f_t);
    }
    if constexpr (M::rolling) {
      const V3 v_r = (-lever) * cross(n, w_diff_k.at(k));
      const V3 xi_r = turned_into_plane(xi_r_k.at(k), n) + hist_dt * v_r;
      xi_r_k.put(k, xi_r);
      const V3 f_r = (-p.rolling.k) * xi_r - p.rolling.gamma * v_r;
      t_pair = lever * cross(n, f_r);
    }
    if constexpr (M::torsion) {
      const double v_o = R * dot(w_diff_k.at(k), n);
      xi_o_k[k] += v_o * hist_dt;
      const double f_o = -p.torsion.k * xi_o_k[k] - p.torsion.gamma * v_o;
      t_pair = t_pair + (R * f_o) * n;
    }
    f_k.put(k, f);
    t_i_k.put(k, t_both + t_pair);
    t_j_k.put(k, t_both - t_pair);
  }
}

}  // namespace

BondedContactNecks::BondedContactNecks(const ContactParams& params, std::vector<Neck> necks,
                                       const ParticleState& state, double radius_m, NeckRestLength rest)
    : NeckModel(std::move(necks), state, radius_m, rest),
      params_(params),
      radius_(radius_m),
      xi_t_(necks_.size()),
      xi_r_(necks_.size()),
      xi_o_(necks_.size(), 0.0) {
  for (const Neck& n : necks_) {
    i_.push_back(n.i);
    j_.push_back(n.j);
  }
  for (Vec3Array* a : {&d_, &dv_, &w_sum_, &w_diff_, &force_i_, &torque_i_, &torque_j_}) a->resize(necks_.size());
}

void BondedContactNecks::add_forces(ParticleState& state, double hist_dt, const ForceScope& scope) {
  with_modes(params_, [&]<class M>() {
    if (!scope.active) {
      if (breakable_) add_forces_impl<M, true>(state, hist_dt);
      else add_forces_impl<M, false>(state, hist_dt);
    } else if (breakable_) {
      add_forces_subset<M, true>(state, hist_dt, scope);
    } else {
      add_forces_subset<M, false>(state, hist_dt, scope);
    }
  });
}

template <class M, bool kTrackEnergy>
void BondedContactNecks::add_forces_impl(ParticleState& s, double hist_dt) {
  gather(s, i_.data(), j_.data(), i_.size());
  const NeckColumns c{columns(d_),      columns(dv_),       columns(w_sum_),    columns(w_diff_),
                      columns(xi_t_),   columns(xi_r_),     xi_o_.data(),       rest_m_.data(),
                      columns(force_i_), columns(torque_i_), columns(torque_j_), i_.size()};
  neck_kernel<M>(params_, radius_, c, hist_dt);
  if constexpr (kTrackEnergy) {
    for (std::size_t k = 0; k < i_.size(); ++k) energy_[k] = energy_J(k, d_.get(k).norm(), false);
  }
  scatter(s, i_.data(), j_.data(), i_.size());
}

template <class M, bool kTrackEnergy>
void BondedContactNecks::add_forces_subset(ParticleState& s, double hist_dt, const ForceScope& scope) {
  subset_.clear();
  subset_i_.clear();
  subset_j_.clear();
  for (std::size_t k = 0; k < i_.size(); ++k) {
    if (!scope.covers(static_cast<std::size_t>(i_[k]), static_cast<std::size_t>(j_[k]))) continue;
    subset_.push_back(k);
    subset_i_.push_back(i_[k]);
    subset_j_.push_back(j_[k]);
  }
  const std::size_t n = subset_.size();
  for (Vec3Array* a : {&subset_xi_t_, &subset_xi_r_}) a->resize(n);
  subset_xi_o_.resize(n);
  subset_rest_.resize(n);
  gather(s, subset_i_.data(), subset_j_.data(), n);
  for (std::size_t m = 0; m < n; ++m) {
    const std::size_t k = subset_[m];
    subset_xi_t_.set(m, xi_t_.get(k));
    subset_xi_r_.set(m, xi_r_.get(k));
    subset_xi_o_[m] = xi_o_[k];
    subset_rest_[m] = rest_m_[k];
  }
  const NeckColumns c{columns(d_),          columns(dv_),         columns(w_sum_),     columns(w_diff_),
                      columns(subset_xi_t_), columns(subset_xi_r_), subset_xi_o_.data(), subset_rest_.data(),
                      columns(force_i_),     columns(torque_i_),    columns(torque_j_),  n};
  neck_kernel<M>(params_, radius_, c, hist_dt);
  for (std::size_t m = 0; m < n; ++m) {
    const std::size_t k = subset_[m];
    xi_t_.set(k, subset_xi_t_.get(m));
    xi_r_.set(k, subset_xi_r_.get(m));
    xi_o_[k] = subset_xi_o_[m];
    if constexpr (kTrackEnergy) energy_[k] = energy_J(k, d_.get(m).norm(), false);
  }
  scatter(s, subset_i_.data(), subset_j_.data(), n);
}

void BondedContactNecks::gather(const ParticleState& s, const int* ends_i, const int* ends_j, std::size_t count) {
  for (std::size_t m = 0; m < count; ++m) {
    const int i = ends_i[m];
    const int j = ends_j[m];
    d_.set(m, s.x[i] - s.x[j]);
    dv_.set(m, s.v[i] - s.v[j]);
    w_sum_.set(m, s.w[i] + s.w[j]);
    w_diff_.set(m, s.w[i] - s.w[j]);
  }
}

void BondedContactNecks::scatter(ParticleState& s, const int* ends_i, const int* ends_j, std::size_t count) const {
  for (std::size_t m = 0; m < count; ++m) {
    const Vec3 f = force_i_.get(m);
    s.f[ends_i[m]] += f;
    s.f[ends_j[m]] -= f;
    s.tau[ends_i[m]] += torque_i_.get(m);
    s.tau[ends_j[m]] += torque_j_.get(m);
  }
}

double BondedContactNecks::energy_J(std::size_t k, double dist_m, bool with_compression) const {
  const double xi_n = dist_m - rest_m_[k];
  const double normal = with_compression || xi_n > 0.0 ? 0.5 * params_.k_n * xi_n * xi_n : 0.0;
  return normal + history_energy(params_, history(k));
}

double BondedContactNecks::neck_energy_J(std::size_t k, const ParticleState& s) const {
  return energy_J(k, (s.x[necks_[k].i] - s.x[necks_[k].j]).norm(), false);
}

double BondedContactNecks::potential_energy(const ParticleState& s) const {
  double e = 0.0;
  for (std::size_t k = 0; k < necks_.size(); ++k) {
    e += energy_J(k, (s.x[necks_[k].i] - s.x[necks_[k].j]).norm(), true);
  }
  return e;
}

void BondedContactNecks::erase_model_data(std::size_t k) {
  const auto at = static_cast<std::ptrdiff_t>(k);
  i_.erase(i_.begin() + at);
  j_.erase(j_.begin() + at);
  xi_t_.erase(k);
  xi_r_.erase(k);
  xi_o_.erase(xi_o_.begin() + at);
  for (Vec3Array* a : {&d_, &dv_, &w_sum_, &w_diff_, &force_i_, &torque_i_, &torque_j_}) a->resize(i_.size());
}

}  // namespace sootfit::dem
