#include "sootfit/dem/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "sootfit/core/errors.hpp"
#include "sootfit/dem/pair_forces.hpp"

namespace sootfit::dem {

namespace {

// A particle that moves more than this fraction of its radius (or more than
// the smallest Hamaker h0) in one step cannot be resolved by the contact
// springs and the steep Hamaker force: the run has gone unstable.
constexpr double kMaxStepFraction = 0.1;
// A neck whose stored energy overshoots its E_crit by more than this factor
// within the step it breaks was not resolved by the time step.
constexpr double kMaxRuptureOvershoot = 10.0;

// The components of a Vec3 array one after the other (x0, y0, z0, x1, ...),
// for the integrator's loops, which the compiler vectorises in this form.
double* components(std::vector<Vec3>& a) { return a.data()->data(); }
const double* components(const std::vector<Vec3>& a) { return a.data()->data(); }

// a += scale * b, component by component (the same operations as on each Vec3).
void add_scaled(std::vector<Vec3>& a, double scale, const std::vector<Vec3>& b) {
  double* __restrict pa = components(a);
  const double* __restrict pb = components(b);
  for (std::size_t k = 0; k < 3 * a.size(); ++k) pa[k] += scale * pb[k];
}

std::string seconds(double s) {
  std::ostringstream o;
  o.precision(3);
  o << s << " s";
  return o.str();
}

}  // namespace

Simulation::Simulation(const SimulationSpec& spec)
    : particles_(spec.particles),
      mass_(spec.particles.mass_kg()),
      inertia_(spec.particles.inertia_kg_m2()),
      state_(spec.positions_m),
      estimate_(estimate_time_step(spec)) {
  const std::size_t n = state_.size();
  if (!spec.velocities_m_s.empty()) state_.v = spec.velocities_m_s;
  if (!spec.angular_velocities_rad_s.empty()) state_.w = spec.angular_velocities_rad_s;
  if (state_.v.size() != n || state_.w.size() != n) {
    throw std::invalid_argument("velocities and angular velocities must have one entry per particle");
  }
  const double R = particles_.radius_m;
  max_step_m_ = kMaxStepFraction * R;
  if (spec.hamaker) max_step_m_ = std::min(max_step_m_, spec.hamaker->h0_m);
  if (spec.substrate && spec.substrate->hamaker) max_step_m_ = std::min(max_step_m_, spec.substrate->hamaker->h0_m);

  if (spec.dt_s > 0.0) {
    dt_s_ = spec.dt_s;
    // Written so that a limit that is not a number fails too.
    if (spec.enforce_stability_limit && !(dt_s_ <= estimate_.dt_stability_limit_s)) {
      throw InstabilityError("time step dt = " + seconds(dt_s_) + " is above the stability limit " +
                             seconds(estimate_.dt_stability_limit_s) + " set by the " + estimate_.limit_source +
                             "; use dt <= " + seconds(estimate_.dt_recommended_s) +
                             " (or leave dt out to choose it automatically)");
    }
  } else {
    if (std::isinf(estimate_.dt_recommended_s)) {
      throw std::invalid_argument("no spring or damper is enabled, so the time step cannot be chosen: give dt");
    }
    if (!(estimate_.dt_recommended_s > 0.0)) {
      throw std::invalid_argument("the automatic time step is " + seconds(estimate_.dt_recommended_s) + " (set by the " +
                                  estimate_.limit_source + "): a stiffness or damping is out of range");
    }
    dt_s_ = estimate_.dt_recommended_s;
    dt_automatic_ = true;
  }

  if (spec.contact || spec.hamaker) {
    const double range = 2.0 * R + (spec.hamaker ? std::max(spec.hamaker->cutoff_gap_m, 0.0) : 0.0);
    pair_list_.emplace(range, spec.skin_m > 0.0 ? spec.skin_m : 0.1 * R);
    std::optional<HamakerLaw> hamaker = spec.hamaker;
    if (hamaker) hamaker->geometry = HamakerGeometry::SphereSphere;
    interactions_.push_back(std::make_unique<PairForces>(spec.contact, hamaker, *pair_list_, R));
  }
  if (spec.substrate && (spec.substrate->contact || spec.substrate->hamaker)) {
    interactions_.push_back(std::make_unique<SubstrateForces>(*spec.substrate, n, R));
  }
  if (spec.air_drag) interactions_.push_back(std::make_unique<AirDrag>(*spec.air_drag, R));
  if (spec.necks && !spec.necks->necks.empty()) {
    necks_ = NeckModel::create(spec.necks->params, spec.necks->necks, state_, R);
    track_orientation_ = necks_->needs_orientation();
  }
  if (pair_list_) pair_list_->build(state_.x, necks_ ? necks_->bonded_pairs() : std::vector<PairIndex>{});
  compute_forces(0.0);
}

void Simulation::add_interaction(std::unique_ptr<Interaction> interaction) {
  interactions_.push_back(std::move(interaction));
  compute_forces(0.0);
}

std::vector<std::string> Simulation::active_interactions() const {
  std::vector<std::string> names;
  for (const auto& it : interactions_) names.push_back(it->name());
  if (necks_) names.push_back("necks:" + necks_->name());
  return names;
}

void Simulation::update_pair_list() {
  if (pair_list_ && pair_list_->needs_rebuild(state_.x)) {
    pair_list_->build(state_.x, necks_ ? necks_->bonded_pairs() : std::vector<PairIndex>{});
  }
}

void Simulation::add_terms(double hist_dt, const ForceScope& scope) {
  for (const auto& it : interactions_) it->add_forces(state_, hist_dt, scope);
  if (necks_) necks_->add_forces(state_, hist_dt, scope);
}

void Simulation::compute_forces(double hist_dt) {
  update_pair_list();
  if (!active_.empty()) {
    if (frozen_part_stale()) evaluate_frozen_part();
    state_.f = frozen_f_;
    state_.tau = frozen_tau_;
    add_terms(hist_dt, ForceScope{&active_, false});
    return;
  }
  for (std::size_t i = 0; i < state_.size(); ++i) {
    state_.f[i].setZero();
    state_.tau[i].setZero();
  }
  add_terms(hist_dt, ForceScope{});
}

void Simulation::set_active_set(std::vector<std::uint8_t> active) {
  if (!active.empty() && active.size() != state_.size()) {
    throw std::invalid_argument("the active set must mark every particle");
  }
  active_ = std::move(active);
  moving_ = static_cast<std::size_t>(std::count_if(active_.begin(), active_.end(), [](std::uint8_t a) { return a != 0; }));
  if (!active_.empty()) evaluate_frozen_part();
  compute_forces(0.0);
}

void Simulation::evaluate_frozen_part() {
  update_pair_list();
  for (std::size_t i = 0; i < state_.size(); ++i) {
    state_.f[i].setZero();
    state_.tau[i].setZero();
  }
  add_terms(0.0, ForceScope{&active_, true});
  frozen_f_ = state_.f;
  frozen_tau_ = state_.tau;
  frozen_x_ = state_.x;
}

bool Simulation::frozen_part_stale() const {
  for (std::size_t i = 0; i < state_.size(); ++i) {
    if (!active_[i] && state_.x[i] != frozen_x_[i]) return true;
  }
  return false;
}

void Simulation::step() {
  const double dt = dt_s_;
  const double half_over_m = 0.5 * dt / mass_;
  const double half_over_i = 0.5 * dt / inertia_;
  const bool scaled = !scaling_.mass.empty();
  // A body's kick over half_dt / s is the kick of a body s times heavier.
  const double half_dt_bodies = scaled ? 0.5 * dt / scaling_.bodies : 0.5 * dt;
  // Half kicks of the particles: with the physical masses, or the
  // relaxation's scaled ones.
  auto kick_particles = [&]() {
    if (!active_.empty()) {  // the resting particles stay at rest
      for (std::size_t i = 0; i < state_.size(); ++i) {
        if (!active_[i]) continue;
        state_.v[i] += (half_over_m / (scaled ? scaling_.mass[i] : 1.0)) * state_.f[i];
        state_.w[i] += (half_over_i / (scaled ? scaling_.inertia[i] : 1.0)) * state_.tau[i];
      }
      return;
    }
    if (!scaled) {
      add_scaled(state_.v, half_over_m, state_.f);
      add_scaled(state_.w, half_over_i, state_.tau);
      return;
    }
    for (std::size_t i = 0; i < state_.size(); ++i) {
      state_.v[i] += (half_over_m / scaling_.mass[i]) * state_.f[i];
      state_.w[i] += (half_over_i / scaling_.inertia[i]) * state_.tau[i];
    }
  };
  double max_speed2 = 0.0;
  double max_spin2 = 0.0;
  kick_particles();
  for (std::size_t i = 0; i < state_.size(); ++i) {
    max_speed2 = std::max(max_speed2, state_.v[i].squaredNorm());
    max_spin2 = std::max(max_spin2, state_.w[i].squaredNorm());
  }
  add_scaled(state_.x, dt, state_.v);
  check_stability(max_speed2, max_spin2);
  for (const auto& it : interactions_) {
    it->kick(half_dt_bodies);
    it->drift(time_s_ + dt, dt);
  }
  if (track_orientation_) {
    for (std::size_t i = 0; i < state_.size(); ++i) {
      const double angle = state_.w[i].norm() * dt;
      if (angle > 0.0) {
        state_.q[i] = (Eigen::Quaterniond(Eigen::AngleAxisd(angle, state_.w[i] / state_.w[i].norm())) * state_.q[i])
                          .normalized();
      }
    }
  }
  compute_forces(dt);
  kick_particles();
  for (const auto& it : interactions_) it->kick(half_dt_bodies);
  time_s_ += dt;
  ++steps_;
  if (necks_ && !ruptures_held_) {
    for (const NeckBreak& b : necks_->break_overstressed(time_s_)) {
      if (pair_list_) pair_list_->unbond(b.i, b.j);
      breaks_.push_back(b);
      check_rupture_resolved(b);
    }
  }
}

std::vector<FreeCoordinate> Simulation::free_coordinates() {
  std::vector<FreeCoordinate> out;
  for (const auto& it : interactions_) {
    if (const auto c = it->free_coordinate()) out.push_back(*c);
  }
  return out;
}

std::vector<std::pair<std::string, std::vector<std::size_t>>> Simulation::touching() const {
  std::vector<std::pair<std::string, std::vector<std::size_t>>> out;
  for (const auto& it : interactions_) out.emplace_back(it->name(), it->touching(state_));
  return out;
}

Simulation::Checkpoint Simulation::checkpoint() const {
  Checkpoint c{state_, pair_list_, {}, necks_ ? necks_->clone() : nullptr, time_s_, steps_, breaks_.size(), dt_s_};
  for (const auto& it : interactions_) c.interactions.push_back(it->clone());
  return c;
}

void Simulation::restore(const Checkpoint& c) {
  state_ = c.state;
  if (pair_list_) *pair_list_ = *c.pair_list;
  for (std::size_t k = 0; k < interactions_.size(); ++k) interactions_[k]->assign_from(*c.interactions[k]);
  if (necks_) necks_ = c.necks->clone();
  time_s_ = c.time_s;
  steps_ = c.steps;
  breaks_.resize(c.breaks);
  dt_s_ = c.dt_s;
}

void Simulation::run(std::uint64_t steps) {
  for (std::uint64_t s = 0; s < steps; ++s) step();
}

void Simulation::check_rupture_resolved(const NeckBreak& b) const {
  // A resolved rupture crosses E_crit by a small step; a step so large that
  // the stored energy jumps far past it is the integration blowing up.
  const double e_crit = b.e_crit_J;
  if (!(e_crit > 0.0) || b.energy_J <= kMaxRuptureOvershoot * e_crit) return;
  std::ostringstream msg;
  msg << "simulation became unstable at step " << steps_ << " (t = " << seconds(time_s_) << "): the neck between particles "
      << b.i << " and " << b.j << " broke with " << b.energy_J / e_crit << " times its critical energy in one step. "
      << step_advice();
  throw InstabilityError(msg.str());
}

void Simulation::check_stability(double max_speed2, double max_spin2) const {
  const double R = particles_.radius_m;
  const double step = max_step_m_ / dt_s_;  // largest resolvable speed, m/s
  // Written so that NaN fails the test.
  if (max_speed2 <= step * step && max_spin2 * R * R <= step * step) return;
  std::ostringstream msg;
  msg << "simulation became unstable at step " << steps_ + 1 << " (t = " << seconds(time_s_ + dt_s_) << "): ";
  if (!std::isfinite(max_speed2) || !std::isfinite(max_spin2)) {
    msg << "velocities are no longer finite";
  } else {
    msg << "a particle moved " << std::sqrt(std::max(max_speed2, max_spin2 * R * R)) * dt_s_
        << " m in one time step, more than the " << max_step_m_
        << " m the interactions can resolve (a tenth of the radius, or the smallest Hamaker h0)";
  }
  msg << ". " << step_advice();
  throw InstabilityError(msg.str());
}

std::string Simulation::step_advice() const {
  const std::string limit = " (stability limit about " + seconds(estimate_.dt_stability_limit_s) + ", set by the " +
                            estimate_.limit_source + ")";
  // At the recommended step already: a smaller one is unlikely to help, the start is to blame.
  if (dt_s_ <= estimate_.dt_recommended_s * (1.0 + 1e-9)) {
    return "The time step dt = " + seconds(dt_s_) + " is already at most the recommended one" + limit +
           ", so a smaller step is unlikely to help: check the starting positions (a particle inside the substrate, "
           "the tip or another particle) and the stiffness and damping values; to rule the step out, try dt <= " +
           seconds(0.5 * dt_s_) + ".";
  }
  // Always a step below the one that failed.
  return "The time step dt = " + seconds(dt_s_) + " is likely too large" + limit + "; try dt <= " +
         seconds(std::min(estimate_.dt_recommended_s, 0.5 * dt_s_)) + ".";
}

double Simulation::kinetic_energy_J() const {
  double e = 0.0;
  for (std::size_t i = 0; i < state_.size(); ++i) {
    e += 0.5 * mass_ * state_.v[i].squaredNorm() + 0.5 * inertia_ * state_.w[i].squaredNorm();
  }
  return e;
}

double Simulation::potential_energy_J() const {
  double e = 0.0;
  for (const auto& it : interactions_) e += it->potential_energy(state_);
  if (necks_) e += necks_->potential_energy(state_);
  return e;
}

Vec3 Simulation::linear_momentum() const {
  Vec3 p = Vec3::Zero();
  for (const Vec3& v : state_.v) p += mass_ * v;
  return p;
}

Vec3 Simulation::angular_momentum() const {
  Vec3 l = Vec3::Zero();
  for (std::size_t i = 0; i < state_.size(); ++i) {
    l += mass_ * state_.x[i].cross(state_.v[i]) + inertia_ * state_.w[i];
  }
  return l;
}

}  // namespace sootfit::dem
