// Experiment::run_quasi_static: the base moves in adaptive steps along the
// quasi-static path, with a relaxation to equilibrium after each step.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>

#include "sootfit/afm/experiment.hpp"
#include "sootfit/afm/hanging_cluster.hpp"
#include "sootfit/core/number_text.hpp"
#include "sootfit/dem/fire_relaxation.hpp"

namespace sootfit::afm {

namespace {

// What touches what, and how many necks broke so far: a snap changes it.
struct Topology {
  std::size_t breaks = 0;
  bool overstressed = false;  // a neck held at or above E_crit (Simulation::hold_ruptures)
  std::map<std::string, std::vector<std::size_t>> touching;  // "tip", "substrate", "pair": who touches, ascending
};

Topology topology_of(const dem::Simulation& sim) {
  Topology t;
  t.breaks = sim.breaks().size();
  t.overstressed = sim.necks_overstressed();
  for (const auto& [name, who] : sim.touching()) {
    const std::string label = name == "tip" || name == "substrate" ? name : "pair";
    if (name != "air_drag") t.touching[label] = who;
  }
  return t;
}

// How far a relaxation moved things: a particle, and the tip (up positive).
struct Moves {
  bool particle_jumped = false;
  double tip_dz_m = 0.0;
  bool any_jump(double jump_m) const { return particle_jumped || std::abs(tip_dz_m) > jump_m; }
};

// The kinds of snap between two topologies, '+'-joined ("" when none).
std::string snap_kind(const Topology& before, const Topology& after, const Moves& moves, double jump_m) {
  std::vector<std::string> kinds;
  if (after.breaks > before.breaks || after.overstressed) kinds.push_back("neck_rupture");
  static const std::vector<std::size_t> none;
  for (const auto& [label, now] : after.touching) {
    const auto was = before.touching.find(label);
    const std::vector<std::size_t>& old = was == before.touching.end() ? none : was->second;
    // Which ones, not how many: one contact opening while another closes is a snap too.
    if (!std::includes(old.begin(), old.end(), now.begin(), now.end())) kinds.push_back(label + "_contact");
    if (!std::includes(now.begin(), now.end(), old.begin(), old.end())) kinds.push_back(label + "_release");
  }
  if (moves.tip_dz_m > jump_m) kinds.push_back("tip_jump_off");
  if (moves.tip_dz_m < -jump_m) kinds.push_back("tip_jump_in");
  if (moves.particle_jumped && kinds.empty()) kinds.push_back("jump");
  std::string out;
  for (const std::string& k : kinds) out += (out.empty() ? "" : "+") + k;
  return out;
}

// A relaxation that moves some particle (or the tip) farther than this
// fraction of the radius, and farther than twice the base step (what a
// particle carried by the tip moves), is a snap even when nothing starts or
// stops touching.
constexpr double kJumpFractionOfRadius = 0.25;

class QuasiStaticRun {
 public:
  QuasiStaticRun(const Scene& scene, dem::Simulation& sim, TipBody& tip, const RunOptions& options,
                 ExperimentResult& result)
      : scene_(scene), path_(*scene.quasi_static), sim_(sim), tip_(tip), options_(options), result_(result) {
    relax_.force_tolerance_N = path_.force_tolerance_N;
    relax_.torque_tolerance_N_m = path_.force_tolerance_N * scene.dem.particles.radius_m;
    relax_.max_steps = path_.max_relax_steps;
    relax_.mass_scaling = path_.mass_scaling;
    relax_.active_set = path_.active_set;
    relax_.settle = [this]() { return tip_.settle_if_free(sim_.state()) || settle_tip_cluster(); };
    const dem::SimulationSpec& spec = scene.dem;
    reach_.radius_m = spec.particles.radius_m;
    reach_.pair_gap_m = spec.hamaker ? spec.hamaker->cutoff_gap_m : 0.0;
    if (spec.substrate) {
      reach_.substrate_z_m = spec.substrate->z_m;
      reach_.substrate_gap_m = 0.0;  // touching: a contact makes the cluster's mode stiff
    }
    const double approach = path_.start_z_m - (path_.turnaround_z_m ? *path_.turnaround_z_m : path_.approach_limit_z_m);
    travel_total_m_ = approach + std::abs(path_.final_z_m - (path_.start_z_m - approach));
  }

  void run() {
    base_z_ = path_.start_z_m;
    tip_.hold_base_at(base_z_);
    const Topology at_start = topology_of(sim_);
    const std::vector<dem::Vec3> x_start = sim_.state().x;
    const double tip_start = tip_.apex().z();
    const dem::RelaxationResult first = dem::relax(sim_, relax_, options_.stop);
    count_relaxation(first);
    work_steps_ += first.steps;
    result_.steps_done = work_steps_;
    if (first.stopped) return stop();
    topology_ = topology_of(sim_);
    const std::string start_snap = snap_kind(at_start, topology_, moves_since(x_start, tip_start), jump_m());
    // Particles placed exactly touching the substrate or each other settle into
    // contact: only what the tip or a neck does at the start is worth a warning.
    const bool tip_or_neck = start_snap.find("tip") != std::string::npos ||
                             start_snap.find("neck") != std::string::npos || start_snap.find("jump") != std::string::npos;
    if (tip_or_neck) {
      result_.warnings.push_back("the start state is not an equilibrium: it snapped (" + start_snap +
                                 ") in the first relaxation, before the curve's first row; start the tip farther "
                                 "away (protocol.start_gap_m) to see that snap in the curve");
    }
    record(first, 0);
    const double turn = path_.turnaround_z_m ? *path_.turnaround_z_m : path_.approach_limit_z_m;
    if (!advance_to(turn, true)) return;
    if (path_.trigger_force_N && apparent_N() < *path_.trigger_force_N) {
      result_.warnings.push_back("the trigger force " + number_text(*path_.trigger_force_N) +
                                 " N was not reached before the approach limit; retracting from there");
    }
    if (path_.dwell_s > 0.0 && !dwell()) return;
    if (path_.final_z_m < base_z_) {
      result_.warnings.push_back("the approach turned at base height " + number_text(base_z_) +
                                 " m, below which the final height " + number_text(path_.final_z_m) +
                                 " m lies: no retraction");
    } else {
      advance_to(path_.final_z_m, false);
    }
  }

  std::uint64_t work_steps() const { return work_steps_; }

 private:
  // Every relaxation's steps and particle-steps (summary.json: relax_moving_share).
  void count_relaxation(const dem::RelaxationResult& r) {
    result_.relaxation_steps += r.steps;
    result_.relaxation_particle_steps += r.particle_steps;
  }

  double apparent_N() const {
    return tip_.coupled() ? scene_.cantilever.k_c_N_m * tip_.deflection_m() : tip_.force_z_N();
  }

  void stop() { result_.complete = false; }
  double jump_m() const { return std::max(kJumpFractionOfRadius * scene_.dem.particles.radius_m, 2.0 * step_now_m_); }

  void record(const dem::RelaxationResult& r, int event) {
    CurveSample s{sim_.time_s(), tip_.apex().z(), tip_.base_z_m(), tip_.force_z_N(), apparent_N()};
    s.relax_steps = r.steps;
    s.relaxed = r.converged;
    s.event = event;
    if (!r.converged) ++result_.unrelaxed_steps;
    result_.steps_done = work_steps_;
    const std::uint64_t every = scene_.output.trajectory_every_steps;
    if (options_.frame && every > 0 && result_.curve.size() % every == 0) options_.frame(result_.curve.size(), sim_, tip_.apex());
    result_.curve.push_back(s);
  }

  // Moves the base to `target` in adaptive steps; with `approach` and a
  // trigger, stops early once the apparent force reaches it. False when stopped.
  bool advance_to(double target, bool approach) {
    const double dir = target < base_z_ ? -1.0 : 1.0;
    const double tiny = 1e-6 * path_.min_step_m;
    double h = path_.step_m;
    bool refining = false;      // a snap lies before refine_until: keep the step small
    double refine_until = 0.0;
    while (dir * (target - base_z_) > tiny) {
      if (options_.stop && options_.stop->load(std::memory_order_relaxed)) {
        stop();
        return false;
      }
      const double step = std::min(h, dir * (target - base_z_));
      step_now_m_ = step;
      const bool can_refine = step > path_.min_step_m * (1.0 + 1e-9);
      Attempt a = attempt(base_z_ + dir * step, can_refine);
      if (!a.stopped && !a.kind.empty() && !can_refine) {
        // The snap is located: take its step again along the real path, on
        // which necks break (with snap_dynamics_s = 0, a relaxation that breaks them).
        sim_.restore(a.before);
        a = attempt(base_z_ + dir * step, false, path_.snap_dynamics_s, true);
      }
      if (a.stopped) {
        sim_.restore(a.before);  // the outputs hold the last equilibrium, not half a trial
        stop();
        return false;
      }
      if (!a.kind.empty() && can_refine) {
        sim_.restore(a.before);
        refining = true;
        refine_until = base_z_ + dir * step;
        h = std::max(0.5 * step, path_.min_step_m);
        continue;
      }
      accept(a, step);
      report_progress();
      if (!a.kind.empty() || dir * (refine_until - base_z_) <= tiny) refining = false;
      if (!refining) h = next_step(h, a.force_change_N);
      if (approach && path_.trigger_force_N && apparent_N() >= *path_.trigger_force_N) return true;
    }
    return true;
  }

  // Where the force changes little (by less than 5 force tolerances over the
  // step), the step doubles up to max_step_m; where it changes by more than
  // 10, a coarse step returns to step_m; a fine step (after a snap) doubles
  // back towards step_m in either case.
  double next_step(double h, double force_change_N) const {
    const double little = 10.0 * path_.force_tolerance_N;
    const double change = std::abs(force_change_N);
    if (change < 0.5 * little) return std::min(2.0 * h, path_.max_step_m);
    if (h >= path_.step_m) return change > little ? path_.step_m : h;
    return std::min(2.0 * h, path_.step_m);
  }

  struct Attempt {
    dem::Simulation::Checkpoint before;
    dem::RelaxationResult relaxation;
    Topology topology;
    std::string kind;
    double energy_released_J = 0.0;
    double force_change_N = 0.0;
    bool stopped = false;
  };

  // Moves the base to z and relaxes (reporting progress on the way). Necks
  // do not break on the way unless `ruptures` (or with dynamics): a neck
  // whose energy at the equilibrium reached is at or above E_crit makes the
  // step a snap (neck_rupture), located like any other and then taken again
  // with `ruptures`, so that where a neck breaks does not depend on how far
  // a relaxation path overshoots the equilibrium. With
  // `give_up_on_snap`, the relaxation stops as soon as the step shows a snap
  // that cannot undo itself (a neck broke, the tip or a particle jumped), so
  // that it is taken again smaller; contacts that open or close for a moment
  // on the way count only in the relaxed state. With `dynamics_s` > 0, the
  // step first runs that long (or until its kinetic energy has died down) with
  // the model's ordinary dynamics: the path of a snap.
  Attempt attempt(double z, bool give_up_on_snap, double dynamics_s = 0.0, bool ruptures = false) {
    Attempt a{sim_.checkpoint(), {}, {}, "", 0.0, 0.0, false};
    struct Held {  // released whatever becomes of the trial
      dem::Simulation& sim;
      Held(dem::Simulation& s, bool held) : sim(s) { sim.hold_ruptures(held); }
      ~Held() { sim.hold_ruptures(false); }
    } held{sim_, !ruptures && dynamics_s == 0.0};
    const std::uint64_t steps_before = sim_.steps_done();
    struct Count {  // every step integrated counts, whatever becomes of the trial
      const dem::Simulation& sim;
      std::uint64_t before;
      std::uint64_t& total;
      ~Count() { total += sim.steps_done() - before; }
    } count{sim_, steps_before, work_steps_};
    const double force_before = apparent_N();
    const std::vector<dem::Vec3> x_before = sim_.state().x;
    const double tip_z_before = tip_.apex().z();
    const double imposed = tip_.coupled() ? 0.0 : z - tip_.base_z_m();  // a rigid tip moves with the base
    const std::size_t breaks_before = sim_.breaks().size();
    tip_.hold_base_at(z);
    sim_.refresh_forces();
    const double energy_start = sim_.potential_energy_J();
    auto moves = [&]() { return moves_since(x_before, tip_z_before + imposed); };
    if (dynamics_s > 0.0 && !run_dynamics(dynamics_s)) {
      a.stopped = true;
      return a;
    }
    dem::RelaxationParams params = relax_;
    // After a snap's ordinary dynamics, the rest of its way down runs with
    // the physical inertia too: where a particle set moving by a snap comes
    // to rest (whether it lands in contact) depends on the path, and the
    // path of the physical inertia is the one the dynamic runs follow
    // (check b, README). Mass scaling is for the equilibria in between.
    if (dynamics_s > 0.0) params.mass_scaling = false;
    params.abandon = [&]() {
      report_progress();
      if (!give_up_on_snap) return false;
      return sim_.breaks().size() > breaks_before || moves().any_jump(jump_m());
    };
    a.relaxation = dem::relax(sim_, params, options_.stop);
    count_relaxation(a.relaxation);
    a.stopped = a.relaxation.stopped;
    if (a.stopped) return a;
    a.energy_released_J = energy_start - sim_.potential_energy_J();
    a.force_change_N = apparent_N() - force_before;
    a.topology = topology_of(sim_);
    a.kind = snap_kind(topology_, a.topology, moves(), jump_m());
    return a;
  }

  // Ordinary dynamics of the particles for at most `duration_s`, stopped
  // early once the kinetic energy has fallen below 1e-4 of its peak; the tip
  // stays where it is meanwhile (TipBody::freeze). False when stopped.
  bool run_dynamics(double duration_s) {
    struct Frozen {
      TipBody& tip;
      explicit Frozen(TipBody& t) : tip(t) { tip.freeze(true); }
      ~Frozen() { tip.freeze(false); }
    } frozen(tip_);
    const auto steps = static_cast<std::uint64_t>(std::ceil(duration_s / sim_.dt_s()));
    double peak = 0.0;
    for (std::uint64_t k = 0; k < steps; ++k) {
      if ((k & 255) == 0 && options_.stop && options_.stop->load(std::memory_order_relaxed)) return false;
      sim_.step();
      if ((k & 63) != 0) continue;
      const double kinetic = sim_.kinetic_energy_J();
      peak = std::max(peak, kinetic);
      if (k > 1000 && kinetic <= 1e-4 * peak) break;
    }
    return true;
  }

  // The tip on its cantilever and the particles it holds (hanging_cluster.hpp)
  // move together on the cantilever spring, a mode far slower than any
  // other, whenever none of them touches the substrate. Its coordinate, the
  // rigid z-shift of tip and cluster, is set here by one secant step: the
  // net force on them (the spring, and the substrate's attraction if any)
  // over the spring's stiffness. A shift changes no force between them. It
  // is kept only when the net force falls and the cluster stays the same
  // (nothing else comes within reach). True when it moved.
  bool settle_tip_cluster() {
    if (!tip_.coupled()) return false;
    const std::vector<dem::PairIndex> necks = sim_.necks() ? sim_.necks()->bonded_pairs() : std::vector<dem::PairIndex>{};
    const std::vector<std::size_t> cluster = hanging_cluster(sim_.state(), tip_.acted_on(sim_.state()), necks, reach_);
    if (cluster.empty()) return false;
    auto net_force = [&]() {
      double f = sim_.free_coordinates().front().force_N;
      for (std::size_t i : cluster) f += sim_.state().f[i].z();
      return f;
    };
    const double net_before = net_force();
    if (std::abs(net_before) < path_.force_tolerance_N) return false;
    const dem::Simulation::Checkpoint before = sim_.checkpoint();
    const double dz = net_before / scene_.cantilever.k_c_N_m;
    dem::ParticleState& s = sim_.mutable_state();
    for (std::size_t i : cluster) {
      s.x[i].z() += dz;
      s.v[i].setZero();
      s.w[i].setZero();
    }
    tip_.shift_on_cantilever(dz);
    sim_.refresh_forces();
    if (std::abs(net_force()) < std::abs(net_before) &&
        hanging_cluster(s, tip_.acted_on(s), necks, reach_) == cluster) {
      return true;
    }
    sim_.restore(before);
    sim_.refresh_forces();
    return false;
  }

  // How far the particles and the tip moved from where they were.
  Moves moves_since(const std::vector<dem::Vec3>& x_before, double tip_z_before) const {
    const double jump = jump_m();
    Moves moves;
    moves.tip_dz_m = tip_.apex().z() - tip_z_before;
    for (std::size_t i = 0; i < x_before.size() && !moves.particle_jumped; ++i) {
      moves.particle_jumped = (sim_.state().x[i] - x_before[i]).squaredNorm() > jump * jump;
    }
    return moves;
  }

  void accept(const Attempt& a, double step) {
    const double force_before = result_.curve.back().force_apparent_N;
    base_z_ = tip_.base_z_m();
    travelled_m_ += step;
    int event = 0;
    if (!a.kind.empty()) {
      SnapEvent e;
      e.id = static_cast<int>(result_.events.size()) + 1;
      e.kind = a.kind;
      e.base_z_m = base_z_;
      e.step_m = step;
      e.row_before = result_.curve.size() - 1;
      e.row_after = result_.curve.size();
      e.force_apparent_before_N = force_before;
      e.force_apparent_after_N = apparent_N();
      e.energy_released_J = a.energy_released_J;
      e.necks_broken = static_cast<int>(a.topology.breaks - topology_.breaks);
      result_.events.push_back(e);
      event = e.id;
    }
    topology_ = a.topology;
    record(a.relaxation, event);
  }

  // Ordinary dynamics with the base held for dwell_s (the tip held still, as
  // in a snap), then relaxed again: the same base height taken as a step of
  // zero. False when stopped.
  bool dwell() {
    step_now_m_ = 0.0;
    Attempt a = attempt(base_z_, false, path_.dwell_s);
    if (a.stopped) {
      sim_.restore(a.before);
      stop();
      return false;
    }
    accept(a, 0.0);
    return true;
  }

  void report_progress() {
    if (!options_.quasi_static_progress) return;
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - last_report_).count() < options_.progress_every_s) return;
    last_report_ = now;
    QuasiStaticProgress p{travelled_m_, travel_total_m_, result_.curve.size(), result_.events.size(),
                          work_steps_, std::chrono::duration<double>(now - start_).count()};
    options_.quasi_static_progress(p);
  }

  const Scene& scene_;
  const QuasiStaticPath& path_;
  dem::Simulation& sim_;
  TipBody& tip_;
  const RunOptions& options_;
  ExperimentResult& result_;
  dem::RelaxationParams relax_;
  ClusterReach reach_;
  Topology topology_;
  double base_z_ = 0.0;
  double step_now_m_ = 0.0;        // the step being tried
  std::uint64_t work_steps_ = 0;   // every step integrated, those of discarded trials too
  double travelled_m_ = 0.0;
  double travel_total_m_ = 0.0;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_report_ = start_;
};

}  // namespace

ExperimentResult Experiment::run_quasi_static(const RunOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  ExperimentResult result;
  result.quasi_static = true;
  QuasiStaticRun run(scene_, *sim_, *tip_, options, result);
  run.run();
  result.steps_done = run.work_steps();  // discarded trials and snap dynamics included
  result.breaks = sim_->breaks();
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace sootfit::afm
