// The quasi-static protocol (afm/quasi_static.hpp): analytic snap positions,
// equilibria, reporting of unrelaxed steps, determinism and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "sootfit/afm/experiment.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/dem/hamaker.hpp"
#include "sootfit/fit/study_support.hpp"
#include "sootfit/io/scene_reader.hpp"

using namespace sootfit;

namespace {

const std::string kStudy = std::string(SOOTFIT_SOURCE_DIR) + "/data/scenes/study_quasi_static/";
constexpr double R = 14e-9;

afm::ExperimentResult run(const afm::Scene& scene) {
  afm::Experiment experiment(scene);
  return experiment.run();
}

const afm::SnapEvent* first_event(const afm::ExperimentResult& r, const std::string& kind) {
  for (const afm::SnapEvent& e : r.events) {
    if (e.kind.find(kind) != std::string::npos) return &e;
  }
  return nullptr;
}

// Gap h* where the slope of the full sphere-sphere attraction equals k_c, by bisection.
double jump_in_gap(double A, double r_tip, double k_c) {
  const double e = 1e-13;
  auto slope = [&](double h) {
    return (dem::sphere_sphere_attraction(A, r_tip, R, h - e) - dem::sphere_sphere_attraction(A, r_tip, R, h + e)) / (2 * e);
  };
  double lo = 1e-9, hi = 50e-9;
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    (slope(mid) > k_c ? lo : hi) = mid;
  }
  return lo;
}

}  // namespace

// Study check a. The tip (R_tip = 20 nm, A = 1e-19 J) on k_c = 0.01 N/m over
// one particle held fast (top at 2R = 28 nm). On approach the branch ends
// where dF/dh = k_c: h* = 2.838 nm, where the cantilever holds F(h*) =
// 1.223e-11 N, so the base stands at top + h* + F(h*)/k_c = 4.061 nm when
// the tip jumps. On retraction the tip holds on until the gap reaches h0,
// where the saturated attraction F(h0) = 1.2176e-10 N is the pull-off force.
TEST(QuasiStatic, JumpToContactAndPullOffMatchTheSphereSphereFormula) {
  const afm::Scene scene = io::read_scene(kStudy + "jump_to_contact.json");
  const afm::ExperimentResult r = run(scene);
  ASSERT_TRUE(r.complete);
  EXPECT_EQ(r.unrelaxed_steps, 0u);

  const double A = 1e-19, r_tip = 20e-9, k_c = 0.01;
  const double h_star = jump_in_gap(A, r_tip, k_c);
  EXPECT_NEAR(h_star, 2.838e-9, 0.002e-9);
  const double base_expected = h_star + dem::sphere_sphere_attraction(A, r_tip, R, h_star) / k_c;
  const afm::SnapEvent* in = first_event(r, "tip_contact");
  ASSERT_NE(in, nullptr);
  // The particle sits 0.2 pm low on the substrate's attraction: negligible.
  const double top = 2 * R;
  EXPECT_NEAR(in->base_z_m - top, base_expected, 0.01 * base_expected);
  EXPECT_LE(in->step_m, scene.quasi_static->min_step_m * (1 + 1e-9));

  const double pull_off = dem::sphere_sphere_attraction(A, r_tip, R, 1e-9);
  EXPECT_NEAR(pull_off, 1.2176e-10, 0.0001e-10);
  double most_tension = 0;
  for (const afm::CurveSample& s : r.curve) most_tension = std::max(most_tension, -s.force_apparent_N);
  EXPECT_NEAR(most_tension, pull_off, 0.01 * pull_off);
  const afm::SnapEvent* off = first_event(r, "tip_jump_off");
  ASSERT_NE(off, nullptr);
  EXPECT_NEAR(-off->force_apparent_before_N, pull_off, 0.01 * pull_off);
  EXPECT_LT(std::abs(off->force_apparent_after_N), 0.01 * pull_off);  // the tip flies free
  EXPECT_GT(off->energy_released_J, 0.0);
}

// Each row of the curve is an equilibrium: pressing a particle on the
// substrate with a stiff cantilever (no Hamaker), the force against base
// travel has the slope of the three springs in series, 1 / (1/k_c + 1/k_tip
// + 1/k_substrate) = 3333 N/m for k_c = k_tip = k_substrate = 1e4 N/m.
TEST(QuasiStatic, PressingGivesTheSeriesStiffnessOfTheSprings) {
  std::vector<io::SceneOverride> o = {io::SceneOverride::parse("cantilever.k_c_N_m=10000"),
                                      io::SceneOverride::parse("hamaker.tip.A_J=0"),
                                      io::SceneOverride::parse("hamaker.substrate.A_J=0"),
                                      io::SceneOverride::parse("protocol.final_height_m=3.2e-8")};
  const afm::Scene scene = io::read_scene(kStudy + "jump_to_contact.json", o);
  const afm::ExperimentResult r = run(scene);
  ASSERT_TRUE(r.complete);
  // The deepest row: the base 1 nm below the top, the force 1e-9 m x 3333 N/m.
  const auto deepest = std::min_element(r.curve.begin(), r.curve.end(),
                                        [](const auto& a, const auto& b) { return a.base_z_m < b.base_z_m; });
  EXPECT_NEAR(deepest->base_z_m, 2 * R - 1e-9, 1e-15);
  EXPECT_NEAR(deepest->force_apparent_N, 1e-9 / 3e-4, 1e-3 * 1e-9 / 3e-4);
  EXPECT_NEAR(deepest->force_tip_N, deepest->force_apparent_N, scene.quasi_static->force_tolerance_N * 2);
}

// A step that does not relax within max_relax_steps is reported, not passed
// off as an equilibrium.
TEST(QuasiStatic, AStepThatDoesNotRelaxIsReported) {
  const afm::Scene scene =
      io::read_scene(kStudy + "jump_to_contact.json", {io::SceneOverride::parse("protocol.max_relax_steps=3")});
  const afm::ExperimentResult r = run(scene);
  EXPECT_GT(r.unrelaxed_steps, 0u);
  std::size_t flagged = 0;
  for (const afm::CurveSample& s : r.curve) flagged += s.relaxed ? 0 : 1;
  EXPECT_EQ(flagged, r.unrelaxed_steps);
}

TEST(QuasiStatic, SameInputsGiveBitwiseTheSameCurve) {
  const afm::Scene scene = io::read_scene(kStudy + "jump_to_contact.json");
  const afm::ExperimentResult a = run(scene), b = run(scene);
  ASSERT_EQ(a.curve.size(), b.curve.size());
  for (std::size_t i = 0; i < a.curve.size(); ++i) {
    EXPECT_EQ(a.curve[i].base_z_m, b.curve[i].base_z_m);
    EXPECT_EQ(a.curve[i].force_apparent_N, b.curve[i].force_apparent_N);
    EXPECT_EQ(a.curve[i].relax_steps, b.curve[i].relax_steps);
  }
}

// A checkpoint taken and restored continues bitwise as if nothing happened.
TEST(QuasiStatic, CheckpointRestoreContinuesBitwise) {
  const afm::Scene scene = io::read_scene(std::string(SOOTFIT_SOURCE_DIR) + "/data/scenes/recovery_dimer.json");
  afm::Experiment a(scene), b(scene);
  auto& sim_a = const_cast<dem::Simulation&>(a.simulation());
  auto& sim_b = const_cast<dem::Simulation&>(b.simulation());
  sim_a.run(500);
  sim_b.run(500);
  const dem::Simulation::Checkpoint c = sim_b.checkpoint();
  sim_b.run(300);
  sim_b.restore(c);
  sim_a.run(700);
  sim_b.run(700);
  for (std::size_t i = 0; i < sim_a.state().size(); ++i) {
    EXPECT_EQ(sim_a.state().x[i], sim_b.state().x[i]);
    EXPECT_EQ(sim_a.state().v[i], sim_b.state().v[i]);
  }
  EXPECT_EQ(a.tip()->force_z_N(), b.tip()->force_z_N());
  EXPECT_EQ(sim_a.time_s(), sim_b.time_s());
}

namespace {

std::string error_of(const std::vector<std::string>& sets) {
  std::vector<io::SceneOverride> o;
  for (const std::string& s : sets) o.push_back(io::SceneOverride::parse(s));
  try {
    io::read_scene(kStudy + "jump_to_contact.json", o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(QuasiStaticInput, DynamicKeysAreUnknown) {
  EXPECT_NE(error_of({"protocol.approach_speed_m_s=1"}).find("approach_speed_m_s"), std::string::npos);
  EXPECT_NE(error_of({"protocol.t_rev_s=1e-8"}).find("t_rev_s"), std::string::npos);
  EXPECT_NE(error_of({"time.duration_s=1e-8"}).find("duration_s"), std::string::npos);
}

TEST(QuasiStaticInput, StepsAndToleranceMustBePositiveAndOrdered) {
  EXPECT_NE(error_of({"protocol.step_m=0"}).find("protocol.step_m"), std::string::npos);
  EXPECT_NE(error_of({"protocol.step_m=-1e-10"}).find("protocol.step_m"), std::string::npos);
  EXPECT_NE(error_of({"protocol.min_step_m=0"}).find("protocol.min_step_m"), std::string::npos);
  const std::string order = error_of({"protocol.min_step_m=2e-10"});
  EXPECT_NE(order.find("protocol.min_step_m"), std::string::npos);
  EXPECT_NE(order.find("at most step_m"), std::string::npos);
  EXPECT_NE(error_of({"protocol.force_tolerance_N=0"}).find("protocol.force_tolerance_N"), std::string::npos);
  const std::string scaling = error_of({"protocol.mass_scaling=1"});
  EXPECT_NE(scaling.find("protocol.mass_scaling"), std::string::npos) << scaling;
  EXPECT_NE(scaling.find("true or false"), std::string::npos) << scaling;
  const std::string active = error_of({"protocol.active_set=\"yes\""});
  EXPECT_NE(active.find("protocol.active_set"), std::string::npos) << active;
  EXPECT_NE(active.find("true or false"), std::string::npos) << active;
}

TEST(QuasiStaticInput, KeysThatDoNotApplyAreUnknownAndTheDwellIsBounded) {
  // The approach limit belongs to a trigger; steps and duration to the dynamic protocols.
  EXPECT_NE(error_of({"protocol.approach_limit_m=1e-6"}).find("unknown key"), std::string::npos)
      << error_of({"protocol.approach_limit_m=1e-6"});
  const std::string both = error_of({"time.steps=10", "time.duration_s=1e-9"});
  EXPECT_NE(both.find("unknown key"), std::string::npos) << both;
  // A dwell of ordinary dynamics beyond 1 us (2e7 steps here) is refused.
  EXPECT_NE(error_of({"protocol.dwell_s=1e-3"}).find("protocol.dwell_s"), std::string::npos);
}

TEST(QuasiStaticInput, ExactlyOneTurnaround) {
  EXPECT_NE(error_of({"protocol.trigger_force_N=1e-10"}).find("exactly one of indentation_m and trigger_force_N"),
            std::string::npos);
}

TEST(QuasiStaticInput, ATipStartingInsideTheAggregateNamesTheParticle) {
  const std::string e = error_of({"protocol.start_gap_m=-2e-9", "protocol.indentation_m=3e-9"});
  EXPECT_NE(e.find("particle 0"), std::string::npos) << e;
  EXPECT_NE(e.find("start_gap_m"), std::string::npos) << e;
}

// A particle deep inside the pyramid is farther than R from each face, yet inside.
TEST(QuasiStaticInput, APyramidTipAroundAParticleIsRefused) {
  const afm::TipGeometry pyramid = afm::TipGeometry::published_pyramid(R);
  const dem::Vec3 apex(0, 0, 0);
  EXPECT_TRUE(afm::inside_tip(pyramid, apex, dem::Vec3(0, 0, 4 * R)));    // on the axis, 4R above the apex
  EXPECT_FALSE(afm::inside_tip(pyramid, apex, dem::Vec3(0, 0, -2 * R)));  // below the apex
  EXPECT_FALSE(afm::inside_tip(pyramid, apex, dem::Vec3(0, 0, 6 * R)));   // above the base
  fit::SceneDocument file = fit::read_scene_document(kStudy + "jump_to_contact.json");
  nlohmann::json& doc = file.doc;
  doc["tip"] = {{"shape", "pyramid"}, {"scale_m", R}};
  doc["protocol"]["start_gap_m"] = -4 * R;  // the apex 3R below the particle's centre
  doc["protocol"]["indentation_m"] = 5 * R;
  try {
    io::read_scene_json(doc, file.path, file.text);
    ADD_FAILURE() << "accepted a tip around a particle";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("particle 0 lies inside the tip"), std::string::npos) << e.what();
  }
}

TEST(QuasiStaticInput, TheFilterModeHasNoTimeAxis) {
  const std::string e = error_of({"cantilever.mode=filter", "cantilever.f0_Hz=7e7"});
  EXPECT_NE(e.find("cantilever.mode"), std::string::npos) << e;
}

// With a trigger force the approach turns at the first equilibrium at or
// above it.
TEST(QuasiStatic, TriggerForceTurnsTheApproach) {
  fit::SceneDocument file = fit::read_scene_document(kStudy + "jump_to_contact.json");
  nlohmann::json& doc = file.doc;
  doc["protocol"].erase("indentation_m");
  doc["protocol"]["trigger_force_N"] = 5e-12;
  const afm::Scene scene = io::read_scene_json(doc, file.path, file.text);
  const afm::ExperimentResult r = run(scene);
  double most = -1;
  for (const afm::CurveSample& s : r.curve) most = std::max(most, s.force_apparent_N);
  EXPECT_GE(most, 5e-12);
  // One step of 0.1 nm on the 0.01 N/m cantilever adds at most 1e-12 N.
  EXPECT_LT(most, 5e-12 + 1.1e-12);
}

// A fragment hanging on the tip (afm/hanging_cluster.hpp). The 20-particle
// aggregate (all 19 necks unbreakable) on a substrate without adhesion
// (hamaker.substrate.A_J = 0), the pyramid tip on a 5e-3 N/m cantilever:
// the tip grabs the aggregate and lifts all of it off. Once the aggregate
// hangs beyond the substrate's reach, nothing outside acts on tip and
// aggregate together but the cantilever, so the apparent force must be
// zero. A per-particle criterion alone stops with up to 20 particles each
// pulled by just under force_tolerance_N, i.e. up to 20 tolerances on the
// tip; the hanging aggregate is moved with the tip to the spring's rest,
// so the curve shows no more than one tolerance there.
TEST(QuasiStatic, AnAggregateHangingOnTheTipLeavesTheCantileverAtRest) {
  const std::vector<io::SceneOverride> o = {io::SceneOverride::parse("cantilever.mode=coupled"),
                                            io::SceneOverride::parse("cantilever.k_c_N_m=0.005"),
                                            io::SceneOverride::parse("hamaker.substrate.A_J=0"),
                                            io::SceneOverride::parse("protocol.final_height_m=1.2e-7")};
  const afm::Scene scene = io::read_scene(kStudy + "aggregate20_rigid_tip.json", o);
  const afm::ExperimentResult r = run(scene);
  ASSERT_TRUE(r.complete);
  EXPECT_EQ(r.unrelaxed_steps, 0u);
  const double tol = scene.quasi_static->force_tolerance_N;
  // The lowest particle of the lifted aggregate lies about 40 nm above the
  // substrate at the end (the deposited aggregate is 3 particles thick,
  // lifted from a 3 nm gap by about 40 nm of base travel beyond its top).
  std::size_t hanging_rows = 0;
  for (const afm::CurveSample& c : r.curve) {
    if (c.base_z_m < 1.1e-7) continue;
    ++hanging_rows;
    EXPECT_LT(std::abs(c.force_apparent_N), tol) << "base at " << c.base_z_m;
  }
  EXPECT_GT(hanging_rows, 0u);
}
