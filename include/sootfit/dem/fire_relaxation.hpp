#pragma once
// Relaxation to mechanical equilibrium by FIRE, the fast inertial relaxation
// engine (Bitzek, Koskinen, Gaehler, Moseler, Gumbsch, Phys. Rev. Lett. 97,
// 170201 (2006)), on top of the simulation's own velocity Verlet step.
//
// After each step the power P = sum F.v + tau.w (+ the free coordinates of
// the bodies) decides: P > 0 mixes each velocity towards its force,
// v <- (1 - alpha) v + alpha |v| F/|F| (translations with the free
// coordinates, rotations apart), and after N_min such steps the step grows
// by f_inc and alpha shrinks by f_alpha; P <= 0 stops every velocity, halves
// the step and restarts alpha. Why it finds the same equilibria as slow
// dynamics: the forces are the model's own, unchanged; FIRE only replaces
// the path's inertia and dissipation, and a state where every static force
// vanishes is an equilibrium whatever path led there. The history springs
// (friction, necks) advance along that path as in any dynamics, so with
// friction the state reached can depend on the path; that is why the
// quasi-static curves are checked against slow dynamic runs (README).
//
// Mass scaling (RelaxationParams::mass_scaling, on by default): the
// relaxation's inertia is not the physical one. Each particle's mass and
// moment of inertia are raised so that a step of scaled_dt_max_factor times
// the simulation's is stable (time_step.hpp, inertia_scale_for), particles
// with fewer necks less than the most crowded one; the free coordinates'
// bodies (the tip) take the most crowded particle's factor. No static force
// depends on inertia, so the equilibria stay where they are; what changes
// is the path, as with FIRE itself.
//
// Active set (RelaxationParams::active_set, off by default): only the
// particles with an unbalanced force or torque (above active_fraction of the
// tolerance) and their neighbours (necks and pair-list partners) move; the
// others rest, their terms among themselves evaluated once and kept
// (Simulation::set_active_set), so that every particle's force is the whole
// of its terms at every step and the equilibrium test is the same. Every
// active_every steps the set widens by the particles (and their neighbours)
// whose forces have grown since; none leaves it within a relaxation. Resting
// particles cannot move an equilibrium (their forces are below the
// tolerance, or they join); what changes is the path, as with FIRE itself,
// and the state is confirmed with every term evaluated. What it saves on an
// aggregate held by stiff necks is small: a load anywhere unbalances the
// whole load path within a few updates (README, Performance).
//
// Equilibrium: with every velocity set to zero, the largest net force on
// any particle and on any free coordinate is below the force tolerance, and
// the largest torque below the torque tolerance.
#include <atomic>
#include <cstdint>
#include <functional>

#include "sootfit/dem/simulation.hpp"

namespace sootfit::dem {

struct RelaxationParams {
  double force_tolerance_N = 0.0;
  double torque_tolerance_N_m = 0.0;
  std::uint64_t max_steps = 0;
  // FIRE's constants, as published.
  int n_min = 5;
  double f_inc = 1.1;
  double f_dec = 0.5;
  double alpha_start = 0.1;
  double f_alpha = 0.99;
  // Largest step: this many times the simulation's step, and at most this
  // fraction of its stability limit: of the physical one without mass
  // scaling; with it, the masses are raised until the step is that fraction.
  double dt_max_factor = 10.0;
  double dt_max_fraction_of_limit = 0.7;
  // Mass scaling (relaxation only; Simulation::set_inertia_scaling): each
  // particle's mass and moment of inertia, and the tip's mass, raised so that
  // the largest step is stable, the particles with fewer necks less than the
  // most crowded one. Inertia does not enter a static force, so it cannot
  // move an equilibrium; it takes the dashpots' limit off the step and
  // evens out the stiffest modes.
  // The largest step is then this many times the simulation's step. On the
  // published aggregate 5 (set A, whose neck dashpots set the physical limit)
  // over 300 nm of retraction, 40 took 0.61 of the steps of 10; 100 took
  // about as many as 40 (the spring-limited regime: beyond it a larger step
  // only means proportionally heavier particles).
  bool mass_scaling = true;
  double scaled_dt_max_factor = 40.0;
  // The active set (above): whether, how often it is chosen, and the share
  // of the tolerances above which a particle counts as unbalanced.
  bool active_set = false;
  std::uint64_t active_every = 50;
  double active_fraction = 0.5;
  // Asked every check_every steps: true gives the relaxation up (the
  // quasi-static protocol stops a step as soon as it snaps, to take it again smaller).
  std::function<bool()> abandon;
  // Asked at the start and as often: true when it moved the state to a known equilibrium of
  // some part of it (the free tip); forces are then re-evaluated.
  std::function<bool()> settle;
  std::uint64_t check_every = 200;
};

struct RelaxationResult {
  bool converged = false;
  bool stopped = false;          // a stop request ended it
  bool abandoned = false;        // params.abandon ended it
  std::uint64_t steps = 0;
  // Particle-steps integrated (steps times the particles moving in each; with
  // the active set, fewer than steps times all).
  std::uint64_t particle_steps = 0;
  double max_force_N = 0.0;      // at the end, with velocities zeroed when converged
  double max_torque_N_m = 0.0;
};

// Largest net force and torque on a particle and on a free coordinate at the
// simulation's last force evaluation.
struct ForceResidual {
  double force_N = 0.0;
  double torque_N_m = 0.0;
};
ForceResidual force_residual(Simulation& sim);

// Relaxes the simulation's state in place. The simulation's dt is restored
// afterwards; its step counter and time advance by the steps taken.
RelaxationResult relax(Simulation& sim, const RelaxationParams& params, const std::atomic<bool>* stop = nullptr);

}  // namespace sootfit::dem
