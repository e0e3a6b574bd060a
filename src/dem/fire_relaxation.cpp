#include "sootfit/dem/fire_relaxation.hpp"

#include <algorithm>
#include <cmath>

namespace sootfit::dem {

namespace {

// Sets every velocity (particles, spins, free coordinates) to zero.
void stop_all(ParticleState& s, std::vector<FreeCoordinate>& free) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.v[i].setZero();
    s.w[i].setZero();
  }
  for (FreeCoordinate& c : free) *c.velocity_m_s = 0.0;
}

// What a FIRE step needs of the state after it, in one pass over the
// particles: the power F.v (translations, rotations and free coordinates),
// the squared norms of the velocities and forces of each kind, and the
// particles' largest force and torque (their part of the residual; a free
// coordinate's force depends on its velocity, so its part is taken after
// the mixing). Each sum runs in particle order, then over the free
// coordinates; with an active set (a non-empty mask), over its particles
// only, while the residual takes every particle.
struct StepSums {
  double power = 0.0;
  double v2 = 0.0, f2 = 0.0;  // translations and free coordinates
  double w2 = 0.0, t2 = 0.0;  // rotations
  ForceResidual particles;
};

StepSums step_sums(const ParticleState& s, const std::vector<FreeCoordinate>& free,
                   const std::vector<std::uint8_t>& active) {
  StepSums out;
  double f2_max = 0.0, t2_max = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double f2 = s.f[i].squaredNorm(), t2 = s.tau[i].squaredNorm();
    f2_max = std::max(f2_max, f2);
    t2_max = std::max(t2_max, t2);
    if (!active.empty() && !active[i]) continue;
    out.power += s.f[i].dot(s.v[i]) + s.tau[i].dot(s.w[i]);
    out.v2 += s.v[i].squaredNorm();
    out.f2 += f2;
    out.w2 += s.w[i].squaredNorm();
    out.t2 += t2;
  }
  out.particles = {std::sqrt(f2_max), std::sqrt(t2_max)};
  for (const FreeCoordinate& c : free) {
    out.power += c.force_N * *c.velocity_m_s;
    out.v2 += *c.velocity_m_s * *c.velocity_m_s;
    out.f2 += c.force_N * c.force_N;
  }
  return out;
}

// FIRE's velocity mixing v <- (1 - alpha) v + alpha |v| F/|F|, for the
// translations (with the free coordinates) and the rotations apart; the
// particles outside a non-empty active set stay at rest.
void mix(ParticleState& s, std::vector<FreeCoordinate>& free, const StepSums& sums, double alpha,
         const std::vector<std::uint8_t>& active) {
  const double scale_v = sums.f2 > 0.0 ? alpha * std::sqrt(sums.v2 / sums.f2) : 0.0;
  const double scale_w = sums.t2 > 0.0 ? alpha * std::sqrt(sums.w2 / sums.t2) : 0.0;
  const bool translations = sums.f2 > 0.0, rotations = sums.t2 > 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!active.empty() && !active[i]) continue;
    if (translations) s.v[i] = (1.0 - alpha) * s.v[i] + scale_v * s.f[i];
    if (rotations) s.w[i] = (1.0 - alpha) * s.w[i] + scale_w * s.tau[i];
  }
  if (translations) {
    for (FreeCoordinate& c : free) *c.velocity_m_s = (1.0 - alpha) * *c.velocity_m_s + scale_v * c.force_N;
  }
}

// Mass scaling: each particle's mass and moment of inertia raised so that
// dt_s is stable, by the factors the most crowded particle needs (the
// stability estimate's coordination) times the share of that crowding a
// particle with fewer necks has (time_step.hpp: the limit falls as
// 0.85/sqrt(z) with z necks on a particle; the factor is taken in proportion
// to that, not its square, which is what the damping-limited modes need and
// more than the spring-limited ones do). The bodies (the tip) take the
// factors of the most crowded particle.
Simulation::InertiaScaling relaxation_inertia(const Simulation& sim, double dt_s) {
  const TimeStepEstimate& e = sim.time_step_estimate();
  const InertiaScale most = inertia_scale_for(e, dt_s);
  const std::size_t n = sim.state().size();
  std::vector<int> degree(n, 0);
  if (sim.necks()) {
    for (const PairIndex& pair : sim.necks()->bonded_pairs()) {
      ++degree[static_cast<std::size_t>(pair.first)];
      ++degree[static_cast<std::size_t>(pair.second)];
    }
  }
  auto crowding = [](int z) { return z >= 2 ? 0.85 / std::sqrt(static_cast<double>(z)) : 1.0; };
  const double crowded = crowding(std::max(e.coordination, 1));
  Simulation::InertiaScaling out;
  out.mass.resize(n);
  out.inertia.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double share = crowded / crowding(degree[i]);  // <= 1
    out.mass[i] = std::max(1.0, most.mass * share);
    out.inertia[i] = std::max(1.0, most.inertia * share);
  }
  out.bodies = most.mass;
  return out;
}

bool within(const ForceResidual& r, const RelaxationParams& p) {
  return r.force_N < p.force_tolerance_N && r.torque_N_m < p.torque_tolerance_N_m;
}

// The active set for the forces now: the particles whose force or torque
// exceeds active_fraction of its tolerance, and their neighbours (the other
// ends of their necks and of their pair-list entries).
std::vector<std::uint8_t> choose_active_set(const Simulation& sim, const RelaxationParams& p) {
  const ParticleState& s = sim.state();
  const std::size_t n = s.size();
  const double f_min = p.active_fraction * p.force_tolerance_N;
  const double t_min = p.active_fraction * p.torque_tolerance_N_m;
  std::vector<std::uint8_t> unbalanced(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    unbalanced[i] = s.f[i].squaredNorm() > f_min * f_min || s.tau[i].squaredNorm() > t_min * t_min;
  }
  std::vector<std::uint8_t> active = unbalanced;
  auto join = [&](std::size_t i, std::size_t j) {
    if (unbalanced[i]) active[j] = 1;
    if (unbalanced[j]) active[i] = 1;
  };
  if (sim.necks()) {
    for (const Neck& neck : sim.necks()->necks()) join(static_cast<std::size_t>(neck.i), static_cast<std::size_t>(neck.j));
  }
  if (sim.pair_list()) {
    for (const PairEntry& e : sim.pair_list()->entries()) join(static_cast<std::size_t>(e.i), static_cast<std::size_t>(e.j));
  }
  return active;
}

// Widens the active set in place by the one chosen for the forces now (a
// particle that has joined stays: letting particles leave again, tried, made
// the set's edge wander and some relaxations never converge), or puts the
// chosen one in place when there is none. A set of every particle is none
// (the empty mask: nothing to leave out).
void widen_active_set(Simulation& sim, const RelaxationParams& p) {
  std::vector<std::uint8_t> active = choose_active_set(sim, p);
  const std::vector<std::uint8_t>& now = sim.active_set();
  for (std::size_t i = 0; i < now.size(); ++i) active[i] |= now[i];
  if (std::all_of(active.begin(), active.end(), [](std::uint8_t a) { return a != 0; })) active.clear();
  if (active == now) return;
  ParticleState& s = sim.mutable_state();
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!active.empty() && !active[i]) {  // resting particles rest
      s.v[i].setZero();
      s.w[i].setZero();
    }
  }
  sim.set_active_set(std::move(active));
}

}  // namespace

ForceResidual force_residual(Simulation& sim) {
  const ParticleState& s = sim.state();
  double f2 = 0.0, t2 = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    f2 = std::max(f2, s.f[i].squaredNorm());
    t2 = std::max(t2, s.tau[i].squaredNorm());
  }
  ForceResidual r{std::sqrt(f2), std::sqrt(t2)};
  for (const FreeCoordinate& c : sim.free_coordinates()) r.force_N = std::max(r.force_N, std::abs(c.force_N));
  return r;
}

RelaxationResult relax(Simulation& sim, const RelaxationParams& p, const std::atomic<bool>* stop) {
  RelaxationResult result;
  ParticleState& s = sim.mutable_state();
  const double dt0 = sim.dt_s();
  double dt_max = std::max(
      dt0, std::min(p.dt_max_factor * dt0, p.dt_max_fraction_of_limit * sim.time_step_estimate().dt_stability_limit_s));
  struct PhysicalInertiaAfter {  // and every particle moving again
    Simulation& sim;
    ~PhysicalInertiaAfter() {
      sim.set_inertia_scaling({});
      if (!sim.active_set().empty()) sim.set_active_set({});
    }
  } physical_after{sim};
  if (p.mass_scaling) {
    dt_max = p.scaled_dt_max_factor * dt0;
    sim.set_inertia_scaling(relaxation_inertia(sim, dt_max / p.dt_max_fraction_of_limit));
  }
  const double dt_min = 0.02 * dt0;
  std::vector<FreeCoordinate> free = sim.free_coordinates();

  // Starts from rest: the static forces decide.
  stop_all(s, free);
  sim.refresh_forces();
  if (p.settle && p.settle()) {
    sim.refresh_forces();
    free = sim.free_coordinates();
  }
  if (p.active_set) widen_active_set(sim, p);
  ForceResidual r = force_residual(sim);
  double dt = dt0, alpha = p.alpha_start;
  int positive = 0;
  bool choose_again = false;  // the active set was lifted: choose it at the next step
  while (!within(r, p)) {
    if (result.steps >= p.max_steps) break;
    if (stop && stop->load(std::memory_order_relaxed)) {
      result.stopped = true;
      break;
    }
    if (result.steps % p.check_every == 0 && result.steps > 0) {
      if (p.abandon && p.abandon()) {
        result.abandoned = true;
        break;
      }
      if (p.settle && p.settle()) {
        sim.refresh_forces();
        free = sim.free_coordinates();
      }
    }
    // (Once every particle moves, the set is not chosen again until it is lifted.)
    if (p.active_set && result.steps > 0 &&
        (choose_again || (!sim.active_set().empty() && result.steps % p.active_every == 0))) {
      widen_active_set(sim, p);
      free = sim.free_coordinates();
      choose_again = false;
    }
    sim.set_dt_s(dt);
    sim.step();
    ++result.steps;
    result.particle_steps += sim.moving_particles();
    free = sim.free_coordinates();
    const StepSums sums = step_sums(s, free, sim.active_set());
    if (sums.power > 0.0) {
      mix(s, free, sums, alpha, sim.active_set());
      if (++positive > p.n_min) {
        dt = std::min(dt * p.f_inc, dt_max);
        alpha *= p.f_alpha;
      }
    } else {
      positive = 0;
      dt = std::max(dt * p.f_dec, dt_min);
      alpha = p.alpha_start;
      stop_all(s, free);
    }
    // The particles' forces are this step's (mixing changes velocities only);
    // the free coordinates' forces follow their velocities.
    r = sums.particles;
    for (const FreeCoordinate& c : sim.free_coordinates()) r.force_N = std::max(r.force_N, std::abs(c.force_N));
    if (within(r, p)) {
      // Confirm at rest: without the dashpots' share the static forces must
      // pass too, with every term evaluated.
      stop_all(s, free);
      if (!sim.active_set().empty()) {
        sim.set_active_set({});
        choose_again = true;
      }
      sim.refresh_forces();
      r = force_residual(sim);
    }
  }
  sim.set_dt_s(dt0);
  result.converged = within(r, p);
  result.max_force_N = r.force_N;
  result.max_torque_N_m = r.torque_N_m;
  return result;
}

}  // namespace sootfit::dem
