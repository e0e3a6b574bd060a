// Checks b and c of the quasi-static protocol (fit/quasi_static_study.hpp,
// README "The quasi-static protocol: validation"), on the scenes of
// data/scenes/study_quasi_static/:
// b. dynamic runs at 1, 0.3, 0.1 and 0.03 m/s approach the quasi-static curve:
//    the RMS difference (outside the settling windows of the snaps, as a
//    fraction of the quasi-static peak force) falls with the speed and is
//    below 3 % at 0.03 m/s;
// c. halving step_m, force_tolerance_N and min_step_m changes the curve by
//    less than 1 % of the peak away from events and moves no event by a
//    coarse step or more.
#include <gtest/gtest.h>

#include <map>

#include "sootfit/afm/experiment.hpp"
#include "sootfit/dem/time_step.hpp"
#include "sootfit/fit/quasi_static_study.hpp"
#include "sootfit/fit/study_support.hpp"
#include "sootfit/io/scene_reader.hpp"

using namespace sootfit;

namespace {

const std::string kStudy = std::string(SOOTFIT_SOURCE_DIR) + "/data/scenes/study_quasi_static/";
constexpr double kSettle_s = 2e-9;  // the study's default settling window

struct Case {
  fit::SceneDocument file;
  afm::Scene scene;
  afm::ExperimentResult quasi_static;
};

afm::ExperimentResult run(const afm::Scene& scene) {
  afm::Experiment experiment(scene);
  return experiment.run();
}

// Runs each scene's quasi-static curve once for all tests of this file.
const Case& quasi_static_case(const std::string& name) {
  static std::map<std::string, Case> cache;
  auto it = cache.find(name);
  if (it == cache.end()) {
    Case c;
    c.file = fit::read_scene_document(kStudy + name + ".json");
    c.scene = io::read_scene_json(c.file.doc, c.file.path, c.file.text);
    c.quasi_static = run(c.scene);
    it = cache.emplace(name, std::move(c)).first;
  }
  return it->second;
}

fit::DynamicComparison dynamic_against_quasi_static(const Case& c, double v) {
  const afm::QuasiStaticPath& path = *c.scene.quasi_static;
  const std::uint64_t every = fit::sample_every_for(0.5 * path.min_step_m, v, dem::time_step_of(c.scene.dem));
  const afm::Scene dyn = io::read_scene_json(fit::dynamic_document(c.file.doc, v, every, c.file.path), c.file.path, c.file.text);
  const afm::ExperimentResult r = run(dyn);
  EXPECT_TRUE(r.complete);
  return fit::compare_dynamic(c.quasi_static, r, v, kSettle_s);
}

// The worst-branch RMS at each speed, fastest first.
std::vector<double> check_b(const std::string& name, const std::vector<double>& speeds) {
  const Case& c = quasi_static_case(name);
  EXPECT_TRUE(c.quasi_static.complete);
  EXPECT_EQ(c.quasi_static.unrelaxed_steps, 0u);
  std::vector<double> worst;
  for (double v : speeds) {
    const fit::DynamicComparison d = dynamic_against_quasi_static(c, v);
    worst.push_back(d.worst_rel());
    std::cout << name << " v = " << v << " m/s: RMS approach " << d.rms_approach_rel << ", retract " << d.rms_retract_rel
              << " (every row " << d.rms_all_approach_rel << ", " << d.rms_all_retract_rel << ")\n";
  }
  return worst;
}

void expect_falls_below(const std::vector<double>& worst, double limit) {
  for (std::size_t k = 1; k < worst.size(); ++k) EXPECT_LT(worst[k], worst[k - 1]) << "speed index " << k;
  EXPECT_LT(worst.back(), limit);
}

fit::RefinementComparison check_c(const std::string& name) {
  const Case& c = quasi_static_case(name);
  const afm::Scene fine =
      io::read_scene_json(fit::refined_document(c.file.doc, *c.scene.quasi_static, c.file.path), c.file.path, c.file.text);
  const afm::ExperimentResult r = run(fine);
  EXPECT_TRUE(r.complete);
  EXPECT_EQ(r.unrelaxed_steps, 0u);
  const fit::RefinementComparison d = fit::compare_refinement(c.quasi_static, r, c.scene.quasi_static->step_m);
  std::cout << name << " half step: RMS change " << d.rms_away_rel << ", max " << d.max_away_rel << ", events "
            << d.events_coarse << "/" << d.events_fine << "/" << d.events_matched << ", shift " << d.max_event_shift_steps
            << " steps\n";
  return d;
}

void expect_converged(const fit::RefinementComparison& d) {
  EXPECT_LT(d.rms_away_rel, 0.01);
  EXPECT_GT(d.events_coarse, 0u);
  EXPECT_EQ(d.events_fine, d.events_coarse);
  EXPECT_EQ(d.events_matched, d.events_coarse);
  EXPECT_LT(d.max_event_shift_steps, 1.0);
}

}  // namespace

// The comparison itself: a curve against itself differs by nothing, and
// the halving of the path's step keeps the other keys.
TEST(QuasiStaticConvergence, ACurveAgainstItselfDiffersByNothing) {
  const Case& c = quasi_static_case("dimer");
  const fit::RefinementComparison d = fit::compare_refinement(c.quasi_static, c.quasi_static, c.scene.quasi_static->step_m);
  EXPECT_EQ(d.rms_away_rel, 0.0);
  EXPECT_EQ(d.max_event_shift_m, 0.0);
  EXPECT_EQ(d.events_matched, d.events_coarse);
  const nlohmann::json fine = fit::refined_document(c.file.doc, *c.scene.quasi_static, c.file.path);
  EXPECT_DOUBLE_EQ(fine["protocol"]["step_m"].get<double>(), 0.5 * c.scene.quasi_static->step_m);
  EXPECT_DOUBLE_EQ(fine["protocol"]["min_step_m"].get<double>(), 0.5 * c.scene.quasi_static->min_step_m);
  EXPECT_EQ(fine["protocol"]["start_gap_m"], c.file.doc["protocol"]["start_gap_m"]);
  const nlohmann::json dyn = fit::dynamic_document(c.file.doc, 0.1, 7, c.file.path);
  EXPECT_EQ(dyn["protocol"]["profile"], "linear");
  EXPECT_EQ(dyn["protocol"]["approach_speed_m_s"], 0.1);
  EXPECT_EQ(dyn["protocol"]["retract_speed_m_s"], 0.1);
  EXPECT_FALSE(dyn["protocol"].contains("step_m"));
  EXPECT_EQ(dyn["protocol"]["final_height_m"], c.file.doc["protocol"]["final_height_m"]);
}

// The settling windows at the ends of the branches: a dynamic curve equal to
// the quasi-static one except at the turnaround and at the stop (where the
// linear profile's tip jumps in velocity and a dashpot passes the jump on)
// differs by nothing outside the windows, and by that spike over every row.
TEST(QuasiStaticConvergence, TheTurnaroundAndTheStopLieInSettlingWindows) {
  afm::ExperimentResult qs, dyn;
  qs.quasi_static = true;
  auto row = [](double z, double f) { return afm::CurveSample{0.0, z, z, f, f, 0, true, 0}; };
  for (int k = 0; k <= 20; ++k) qs.curve.push_back(row(20e-9 - k * 1e-9, -1e-10 * k / 20.0));   // approach to 0
  for (int k = 1; k <= 20; ++k) qs.curve.push_back(row(k * 1e-9, -1e-10 * (20 - k) / 20.0));  // retract
  dyn.curve = qs.curve;
  dyn.curve[20].force_apparent_N += 5e-10;   // the turnaround
  dyn.curve.back().force_apparent_N += 2e-10;  // the stop
  const double v = 0.1, settle = 2e-9;  // windows of v * settle = 0.2 nm, less than a row
  const fit::DynamicComparison d = fit::compare_dynamic(qs, dyn, v, settle);
  EXPECT_EQ(d.rms_approach_rel, 0.0);
  EXPECT_EQ(d.rms_retract_rel, 0.0);
  EXPECT_GT(d.rms_all_approach_rel, 0.5);
  EXPECT_GT(d.rms_all_retract_rel, 0.5);
}

// Check b on the dimer: the neck stretches under the tip attraction until it
// breaks at about 0.8 nN and particle 1 jumps to the tip. Away from the snap
// the dynamic curve differs only by the dashpot forces, which scale with v,
// so the RMS falls with v and is below 3 % at 0.03 m/s: 5.6, 1.3, 0.44 and
// 0.13 % (the approach; the retraction 0.0095-0.0098 %, at 1 m/s every one of
// its rows within a window). What made it fail before (2026-12-24: the
// approach 77 % at 0.3 m/s, the retraction 3.9 % at 0.03 m/s) were single
// rows at the turnaround and at the stop, where the linear profile's tip
// jumps in velocity and the tip contact's dashpot passes gamma_n times the
// jump on at once (0.15 nN at the stop at 0.03 m/s, 19 % of the peak): those
// rows now lie in settling windows, as the run's start always did.
TEST(QuasiStaticConvergence, CheckBDimerDynamicsApproachTheQuasiStaticCurve) {
  expect_falls_below(check_b("dimer", {1.0, 0.3, 0.1, 0.03}), 0.03);
}

// Check b on chain3. When the end particle jumps to the tip (4.9 nm gap),
// the impact breaks neck 1-2 (3.1e-20 J against E_crit = 3e-20 J) at every
// speed: the jump is driven by the Hamaker force, not by the tip. The
// quasi-static protocol runs each located snap along the ordinary dynamics
// before relaxing it, so it breaks the neck too. The dynamic run crosses
// that fold later than the quasi-static one (0.05-0.09 nm at 0.03 m/s), so
// the snap's window runs to the dynamic jump (the next test). Measured
// (2026-12-25): the worse branch 0.79, 0.68, 0.672, 0.669 % at 1, 0.3, 0.1,
// 0.03 m/s: it falls, and below 3 %, but to a floor: about 0.67 % stays at
// every speed (after the impact the freed particle comes to rest a little
// differently, with friction), so the fall from 0.1 to 0.03 m/s is 0.003 %
// of the peak.
TEST(QuasiStaticConvergence, CheckBChain3DynamicsApproachTheQuasiStaticCurve) {
  expect_falls_below(check_b("chain3", {1.0, 0.3, 0.1, 0.03}), 0.03);
}

// Check b on the deposited 20-particle aggregate on its cantilever
// (aggregate20.json: set A physics, the published pyramid tip, k_c = 0.01
// N/m). The dynamic runs' cantilever is critically damped at f0 = 300 MHz,
// so its ring-down after the jump (1/omega0 = 0.53 ns) lies in the snap's
// window; the dynamic jump lags the fold as in chain3. Measured
// (2026-12-25): the approach 3.48, 1.59, 0.796, 0.511 %, the retraction
// 0.484, 0.465, 0.459, 0.456 %. Both fall to a floor of 0.46 %: after the
// jump the tip rests 77 pm higher in the quasi-static run than in the
// dynamic ones (a rest state that follows the snap's path, as in chain3),
// k_c x 77 pm = 7.7e-13 N. The dynamic run at 0.03 m/s is about 25 s.
// The same aggregate under a rigidly held tip (aggregate20_rigid_tip.json)
// fails checks b and c: the tip drags its substrate contacts along their
// Coulomb limits (README).
TEST(QuasiStaticConvergence, CheckBAggregate20DynamicsApproachTheQuasiStaticCurve) {
  expect_falls_below(check_b("aggregate20", {1.0, 0.3, 0.1, 0.03}), 0.03);
}

// A snap's window runs to where the dynamic run makes it (its largest force
// step after the quasi-static snap): a dynamic curve whose jump comes two
// rows later than the quasi-static one's differs by nothing outside the
// windows, and by the lag over every row.
TEST(QuasiStaticConvergence, ASnapsWindowRunsToTheDynamicJump) {
  afm::ExperimentResult qs;
  qs.quasi_static = true;
  auto row = [](double z, double f) { return afm::CurveSample{0.0, z, z, f, f, 0, true, 0}; };
  auto force = [](int k, int jump) { return k < jump ? -1e-10 * k / 10.0 : -1e-12; };
  for (int k = 0; k <= 20; ++k) qs.curve.push_back(row(20e-9 - k * 1e-9, force(k, 10)));  // approach to 0
  for (int k = 1; k <= 5; ++k) qs.curve.push_back(row(k * 1e-9, -1e-12));                  // retract
  afm::SnapEvent e;
  e.id = 1;
  e.kind = "tip_contact";
  e.row_before = 9;
  e.row_after = 10;
  e.base_z_m = qs.curve[10].base_z_m;
  qs.curve[10].event = 1;
  qs.events.push_back(e);
  afm::ExperimentResult dyn = qs;
  for (int k = 0; k <= 20; ++k) dyn.curve[static_cast<std::size_t>(k)].force_apparent_N = force(k, 12);
  const fit::DynamicComparison d = fit::compare_dynamic(qs, dyn, 0.1, 2e-9);
  EXPECT_EQ(d.rms_approach_rel, 0.0);
  EXPECT_GT(d.rms_all_approach_rel, 0.2);
}

// Check c: halving step_m, force_tolerance_N and min_step_m changes each
// curve by less than 1 % of its peak force away from the events, and moves
// no event by a coarse step (the events are located to min_step_m = step_m / 16).
TEST(QuasiStaticConvergence, CheckCDimerConvergesInStepAndTolerance) { expect_converged(check_c("dimer")); }
TEST(QuasiStaticConvergence, CheckCChain3ConvergesInStepAndTolerance) { expect_converged(check_c("chain3")); }
// The deposited 20-particle aggregate on the instrument's soft cantilever
// (aggregate20.json: set A physics, the published pyramid tip, k_c = 0.01
// N/m): the tip jumps onto the probe, pushes with 0.02 nN and pulls with up
// to 0.17 nN, loads the aggregate carries through its necks and substrate
// contacts. Measured (2026-12-25): 0.194 % RMS change, the jump moved by half
// a coarse step.
TEST(QuasiStaticConvergence, CheckCAggregate20ConvergesInStepAndTolerance) { expect_converged(check_c("aggregate20")); }

namespace {

const afm::SnapEvent* first_event_breaking(const afm::ExperimentResult& r) {
  for (const afm::SnapEvent& e : r.events) {
    if (e.necks_broken > 0) return &e;
  }
  return nullptr;
}

// The part of a curve before its first neck rupture (a branch point: where
// the freed particle comes to rest can depend on the path at the level of
// the force tolerance), with the events before it.
afm::ExperimentResult before_first_rupture(const afm::ExperimentResult& r) {
  afm::ExperimentResult out = r;
  out.events.clear();
  for (const afm::SnapEvent& e : r.events) {
    if (e.necks_broken > 0) {
      out.curve.resize(e.row_before + 1);
      break;
    }
    out.events.push_back(e);
  }
  return out;
}

}  // namespace

// Mass scaling (dem::RelaxationParams::mass_scaling, issue 18): inertia enters
// no static force, so relaxing with scaled masses must reach the same
// equilibria as relaxing with the physical ones. Compared like check c (the
// relaxation path only differs, not the settings): the same events at the
// same base heights (shift at most one min_step_m, since both locate a snap
// to within min_step_m), and away from them a difference of the apparent
// force of at most a few force tolerances: each run stops once every net
// force is below force_tolerance_N, so two runs of one equilibrium differ by
// about that much, not by more. The dimer is compared whole. chain3 up to
// its neck rupture, whose base height must agree to within min_step_m: after
// it, where the freed particles come to rest follows the path of the snap's
// relaxation (with friction, a path-dependent state), and the two curves
// differ by up to 19 tolerances (of 5e-13 N, against a peak of 3.4e-10 N).
TEST(QuasiStaticConvergence, MassScalingReachesTheSameEquilibria) {
  for (const std::string name : {"dimer", "chain3"}) {
    const Case& c = quasi_static_case(name);
    ASSERT_TRUE(c.scene.quasi_static->mass_scaling) << "the scenes relax with mass scaling by default";
    afm::Scene physical = c.scene;
    physical.quasi_static->mass_scaling = false;
    const afm::ExperimentResult r = run(physical);
    ASSERT_TRUE(r.complete);
    EXPECT_EQ(r.unrelaxed_steps, 0u);
    const double min_step = c.scene.quasi_static->min_step_m;
    const afm::SnapEvent* rupture_scaled = first_event_breaking(c.quasi_static);
    const afm::SnapEvent* rupture_physical = first_event_breaking(r);
    ASSERT_EQ(rupture_scaled == nullptr, rupture_physical == nullptr) << name;
    if (rupture_scaled) EXPECT_LE(std::abs(rupture_scaled->base_z_m - rupture_physical->base_z_m), min_step * (1 + 1e-9));
    const bool whole = name == "dimer";
    const fit::RefinementComparison d =
        whole ? fit::compare_refinement(c.quasi_static, r, c.scene.quasi_static->step_m)
              : fit::compare_refinement(before_first_rupture(c.quasi_static), before_first_rupture(r),
                                        c.scene.quasi_static->step_m);
    const double tol = c.scene.quasi_static->force_tolerance_N;
    std::cout << name << (whole ? "" : " before its rupture") << ", physical inertia: max change "
              << d.max_away_rel * d.peak_N / tol << " tolerances, events " << d.events_coarse << "/" << d.events_fine
              << "/" << d.events_matched << ", shift " << d.max_event_shift_m / min_step
              << " min steps; relaxation steps " << r.steps_done << " physical, " << c.quasi_static.steps_done
              << " scaled\n";
    EXPECT_GT(d.events_coarse, 0u) << name;
    EXPECT_EQ(d.events_matched, d.events_coarse) << name;
    EXPECT_EQ(d.events_fine, d.events_coarse) << name;
    EXPECT_LE(d.max_event_shift_m, min_step * (1 + 1e-9)) << name;
    EXPECT_LT(d.max_away_rel * d.peak_N, 5 * tol) << name;
  }
}

// The active set (dem::RelaxationParams::active_set, issue 18): resting
// particles keep forces below the tolerance or join the set, and the state is
// confirmed with every term evaluated, so the equilibria are those of the full
// relaxation; compared as for mass scaling above (the same events within one
// min_step_m; away from them a few force tolerances), chain3 up to its neck
// rupture. The set must have left particles at rest in some steps (chain3:
// 94 % of the particle-steps moved), or the comparison would test nothing
// (the dimer's set is always both particles). Not aggregate20_rigid_tip: its curve
// follows the relaxation path through friction (check c fails there, and
// mass scaling moved it onto another branch); the active set, which leaves
// 0.15 % of its particle-steps out, moves it onto another branch too (RMS
// change 69 % of the peak, the same single event at the same base height).
TEST(QuasiStaticConvergence, ActiveSetReachesTheSameEquilibria) {
  for (const std::string name : {"chain3"}) {
    const Case& c = quasi_static_case(name);
    ASSERT_FALSE(c.scene.quasi_static->active_set) << "the scenes relax every particle by default";
    EXPECT_EQ(c.quasi_static.relaxation_particle_steps, c.quasi_static.relaxation_steps * c.scene.dem.positions_m.size());
    afm::Scene with_set = c.scene;
    with_set.quasi_static->active_set = true;
    const afm::ExperimentResult r = run(with_set);
    ASSERT_TRUE(r.complete);
    EXPECT_EQ(r.unrelaxed_steps, 0u);
    const double n = static_cast<double>(c.scene.dem.positions_m.size());
    const double moving = static_cast<double>(r.relaxation_particle_steps) / (static_cast<double>(r.relaxation_steps) * n);
    EXPECT_LT(moving, 1.0) << name << ": the active set left no particle at rest";
    const double min_step = c.scene.quasi_static->min_step_m;
    const afm::SnapEvent* rupture_full = first_event_breaking(c.quasi_static);
    const afm::SnapEvent* rupture_set = first_event_breaking(r);
    ASSERT_EQ(rupture_full == nullptr, rupture_set == nullptr) << name;
    if (rupture_full) EXPECT_LE(std::abs(rupture_full->base_z_m - rupture_set->base_z_m), min_step * (1 + 1e-9));
    const fit::RefinementComparison d = fit::compare_refinement(before_first_rupture(c.quasi_static),
                                                                before_first_rupture(r), c.scene.quasi_static->step_m);
    const double tol = c.scene.quasi_static->force_tolerance_N;
    std::cout << name << ", active set: moving share " << moving << ", max change " << d.max_away_rel * d.peak_N / tol
              << " tolerances, events " << d.events_coarse << "/" << d.events_fine << "/" << d.events_matched
              << ", shift " << d.max_event_shift_m / min_step << " min steps, RMS " << d.rms_away_rel << " of the peak; relaxation steps " << r.relaxation_steps
              << " with the set, " << c.quasi_static.relaxation_steps << " without\n";
    EXPECT_GT(d.events_coarse, 0u) << name;
    EXPECT_EQ(d.events_matched, d.events_coarse) << name;
    EXPECT_EQ(d.events_fine, d.events_coarse) << name;
    EXPECT_LE(d.max_event_shift_m, min_step * (1 + 1e-9)) << name;
    EXPECT_LT(d.max_away_rel * d.peak_N, 5 * tol) << name;
  }
}
