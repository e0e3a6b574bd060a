// Extreme cases: scenes built from the shipped ones plus --set style
// overrides, pushed to stiff, soft, sticky, slippery, fast and ill-posed
// corners. Each case either runs to completion with finite, physically
// bounded results or stops with sootfit::InstabilityError, as its comment
// states (with the numbers behind the expectation).
//
// "Bounded" means:
// - without a tip (dem::Simulation from scene.dem): the total energy
//   kinetic_energy_J() + potential_energy_J() never exceeds its initial value
//   (no source of energy acts), every coordinate stays finite and within 1 um
//   of its start;
// - with a tip (afm::Experiment): the tip can do work, so instead every
//   particle stays below 100 m/s, finite and within 1 um of its start, and
//   every curve value is finite.
//
// Runs are short (time.steps small); the whole suite takes about a second.
// Parameter sets are those of physics.md section 9; R = 14 nm, rho = 1700
// kg/m^3, m = 1.954e-20 kg.
//
// Four tests below fail on purpose: they document engine bugs (see the
// comments marked "ENGINE BUG"); they are left in place, not fixed here.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sootfit/afm/experiment.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/dem/simulation.hpp"
#include "sootfit/dem/time_step.hpp"
#include "sootfit/io/scene_reader.hpp"

namespace {

namespace fs = std::filesystem;
using namespace sootfit;
using dem::Vec3;

constexpr double kR = 1.4e-8;           // particle radius of every shipped scene, m
constexpr double kCutoffGap = 1.4e-8;   // hamaker.cutoff_gap_m of every shipped scene, m
constexpr double kMaxSpeed = 100.0;     // m/s, bound for tip scenes
constexpr double kMaxDisplacement = 1e-6;  // m

double particle_mass() { return dem::ParticleProperties{kR, 1700.0}.mass_kg(); }

std::string scene_path(const std::string& name) { return std::string(SOOTFIT_SOURCE_DIR) + "/data/scenes/" + name; }

std::string num(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}
std::string set(const std::string& key, double value) { return key + "=" + num(value); }

afm::Scene load(const std::string& scene, const std::vector<std::string>& assignments) {
  std::vector<io::SceneOverride> overrides;
  for (const std::string& a : assignments) overrides.push_back(io::SceneOverride::parse(a));
  return io::read_scene(scene_path(scene), overrides);
}

std::vector<std::string> operator+(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// Set B necks (physics.md section 9): k_n,b = 1e6, k_t,b = k_r,b = k_o,b =
// 1e7 N/m, neck dampings 10 x set A.
const std::vector<std::string> kSetBNecks = {
    "necks.springs.normal.k_N_m=1e6",          "necks.springs.sliding.k_N_m=1e7",
    "necks.springs.rolling.k_N_m=1e7",         "necks.springs.torsion.k_N_m=1e7",
    "necks.springs.normal.gamma_kg_s=1.25e-6", "necks.springs.sliding.gamma_kg_s=2.5e-7",
    "necks.springs.rolling.gamma_kg_s=6.25e-8", "necks.springs.torsion.gamma_kg_s=6.25e-8"};

// Every damping of the contact, substrate and neck blocks set to zero.
std::vector<std::string> all_dampings_zero() {
  std::vector<std::string> o;
  for (const std::string block : {"contact.", "substrate.contact.", "necks.springs."}) {
    for (const std::string mode : {"normal", "sliding", "rolling", "torsion"}) o.push_back(block + mode + ".gamma_kg_s=0");
  }
  return o;
}

// ---------------------------------------------------------------- runs ---

struct FreeRun {
  double dt = 0.0;
  bool dt_automatic = false;
  std::size_t necks_at_start = 0;
  std::uint64_t steps = 0;
  double e0 = 0.0, e_max = -INFINITY, e_min = INFINITY, e_end = 0.0;
  double max_rise_per_step = -INFINITY;  // largest E(t_k) - E(t_{k-1})
  double v_max = 0.0, d_max = 0.0;
  double p_max = 0.0;                    // largest |total linear momentum|
  bool finite = true;
  std::vector<dem::NeckBreak> breaks;
};

// Steps scene.dem (no tip) for scene.steps steps, measuring the energy after
// every step. Exceptions (InstabilityError) propagate.
FreeRun run_free(const afm::Scene& scene) {
  FreeRun r;
  dem::Simulation sim(scene.dem);
  r.dt = sim.dt_s();
  r.dt_automatic = sim.dt_automatic();
  r.necks_at_start = sim.necks() ? sim.necks()->necks().size() : 0;
  r.e0 = sim.kinetic_energy_J() + sim.potential_energy_J();
  double previous = r.e0;
  const std::vector<Vec3>& x0 = scene.dem.positions_m;
  for (std::uint64_t k = 0; k < scene.steps; ++k) {
    sim.step();
    const double e = sim.kinetic_energy_J() + sim.potential_energy_J();
    r.e_max = std::max(r.e_max, e);
    r.e_min = std::min(r.e_min, e);
    r.max_rise_per_step = std::max(r.max_rise_per_step, e - previous);
    previous = e;
    r.finite = r.finite && std::isfinite(e);
    const dem::ParticleState& s = sim.state();
    for (std::size_t i = 0; i < s.size(); ++i) {
      r.finite = r.finite && s.x[i].allFinite() && s.v[i].allFinite() && s.w[i].allFinite();
      r.v_max = std::max(r.v_max, s.v[i].norm());
      r.d_max = std::max(r.d_max, (s.x[i] - x0[i]).norm());
    }
    r.p_max = std::max(r.p_max, sim.linear_momentum().norm());
  }
  r.e_end = previous;
  r.steps = sim.steps_done();
  r.breaks = sim.breaks();
  return r;
}

// Completes (no exception) and never gains energy beyond `tolerance_J`.
void expect_free_bounded(const FreeRun& r, double tolerance_J) {
  EXPECT_TRUE(r.finite);
  EXPECT_LE(r.e_max, r.e0 + tolerance_J) << "energy appeared from nowhere: E0 = " << r.e0 << " J, max E = " << r.e_max
                                         << " J";
  EXPECT_LT(r.d_max, kMaxDisplacement);
}

struct TipRun {
  double dt = 0.0;
  bool dt_automatic = false;
  double dt_stability_limit = 0.0;
  std::size_t necks_at_start = 0;
  afm::ExperimentResult result;
  double v_max = 0.0, d_max = 0.0;
  bool finite = true;
  double g_max = 0.0;  // max |force_tip_N| over the curve
  double f_max = 0.0;  // max |force_apparent_N| over the curve
};

// Runs an experiment with a frame every step (particle speeds and
// displacements) and a curve sample every step.
TipRun run_tip(afm::Scene scene) {
  scene.output.trajectory_every_steps = 1;
  scene.output.sample_every_steps = 1;
  TipRun r;
  afm::Experiment experiment(scene);
  const dem::Simulation& sim = experiment.simulation();
  r.dt = sim.dt_s();
  r.dt_automatic = sim.dt_automatic();
  r.dt_stability_limit = sim.time_step_estimate().dt_stability_limit_s;
  r.necks_at_start = sim.necks() ? sim.necks()->necks().size() : 0;
  const std::vector<Vec3> x0 = scene.dem.positions_m;
  afm::RunOptions options;
  options.frame = [&](std::uint64_t, const dem::Simulation& s, const Vec3& apex) {
    const dem::ParticleState& st = s.state();
    r.finite = r.finite && apex.allFinite();
    for (std::size_t i = 0; i < st.size(); ++i) {
      r.finite = r.finite && st.x[i].allFinite() && st.v[i].allFinite() && st.w[i].allFinite();
      r.v_max = std::max(r.v_max, st.v[i].norm());
      r.d_max = std::max(r.d_max, (st.x[i] - x0[i]).norm());
    }
  };
  r.result = experiment.run(options);
  for (const afm::CurveSample& c : r.result.curve) {
    r.finite = r.finite && std::isfinite(c.time_s) && std::isfinite(c.tip_z_m) && std::isfinite(c.base_z_m) &&
               std::isfinite(c.force_tip_N) && std::isfinite(c.force_apparent_N);
    r.g_max = std::max(r.g_max, std::abs(c.force_tip_N));
    r.f_max = std::max(r.f_max, std::abs(c.force_apparent_N));
  }
  return r;
}

void expect_tip_bounded(const TipRun& r, std::uint64_t steps) {
  EXPECT_TRUE(r.result.complete);
  EXPECT_EQ(r.result.steps_done, steps);
  EXPECT_TRUE(r.finite);
  EXPECT_LT(r.v_max, kMaxSpeed);
  EXPECT_LT(r.d_max, kMaxDisplacement);
}

// Runs `body`, turning an escaped exception into a test failure with its message.
template <class F>
void expect_completes(F&& body) {
  try {
    body();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected the run to complete, got: " << e.what();
  }
}

// ------------------------------------------------------------- fixture ---

class Extreme : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    dir_ = fs::temp_directory_path() / ("sootfit_extreme_" + std::to_string(::getpid()) + "_" + test);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }

  // Writes an xyz aggregate (coordinates in units of R) and returns its absolute path.
  std::string write_xyz(const std::string& name, const std::vector<Vec3>& centres_in_R) const {
    const fs::path path = fs::absolute(dir_ / name);
    std::ofstream out(path);
    out << "x,y,z\n";
    char line[128];
    for (const Vec3& c : centres_in_R) {
      std::snprintf(line, sizeof line, "%.17g,%.17g,%.17g\n", c.x(), c.y(), c.z());
      out << line;
    }
    return path.string();
  }

  // A five-particle tree (particle 1 has three necks, the others one or two)
  // in one plane, then tilted by 0.4 rad about (1, 2, 3) so that it meets the
  // substrate one particle at a time and every neck mode gets excited.
  // Touching pairs are exactly 2 apart; `scale` stretches every distance.
  std::string kinked5(double scale = 1.0) const {
    const double s3 = std::sqrt(3.0);
    const std::vector<Vec3> flat = {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(3, s3, 0), Vec3(3, -s3, 0), Vec3(5, s3, 0)};
    const Eigen::Matrix3d tilt = Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized()).toRotationMatrix();
    std::vector<Vec3> tilted;
    for (const Vec3& p : flat) tilted.push_back(tilt * (scale * p));
    return write_xyz(scale == 1.0 ? "kinked5.xyz" : "kinked5_stretched.xyz", tilted);
  }

  // bench_deposition_N50.json with our aggregate: set A contact and necks
  // (every touching pair necked, necks never break), A = 1e-19 J, h0 = 1 nm,
  // the aggregate centred, its lowest centre 1.4 nm above contact with the
  // substrate, falling at 1 m/s; given dt = 5e-14 s.
  static std::vector<std::string> free_base(const std::string& aggregate_file) {
    return {"aggregate.file=" + aggregate_file, "aggregate.format=xyz", set("aggregate.length_unit_m", kR)};
  }

  fs::path dir_;
};

// ------------------------------------------------------------------ cases ---

// Set B necks at the automatic step (time.dt_s = "auto"). The stiffest spring
// is the neck sliding spring on the pair inverse mass 7/m: omega =
// sqrt(7 k_t,b / m) = 5.99e13 rad/s, so 2/omega = 3.34e-14 s; the strongest
// damping is gamma_n,b = 1.25e-6 kg/s on 2/m, rate 1.28e14 1/s, so the
// automatic step is 0.5/rate = 3.91e-15 s, 8.5x below 2/omega.
// Expected: completes and bounded. On chain3_pull the probed end particle
// jumps to the tip (A_tip = 1e-17 J) at up to 34 m/s within 1e5 steps
// (0.39 ns); the free five-particle tree falls onto the substrate and loses
// energy.
TEST_F(Extreme, StiffNecksSetBAtTheAutomaticStepComplete) {
  const double omega = std::sqrt(7.0 * 1e7 / particle_mass());
  expect_completes([&] {
    const afm::Scene scene = load("chain3_pull.json", kSetBNecks + std::vector<std::string>{"time.dt_s=auto", "time.steps=100000"});
    const TipRun r = run_tip(scene);
    EXPECT_TRUE(r.dt_automatic);
    EXPECT_LT(r.dt, 2.0 / omega);
    EXPECT_LE(r.dt, 0.3 / omega);  // also inside the accuracy bound
    EXPECT_EQ(r.dt, dem::estimate_time_step(scene.dem).dt_recommended_s);
    expect_tip_bounded(r, scene.steps);
    EXPECT_GT(r.v_max, 1.0);  // the jump to the tip did happen
  });
  expect_completes([&] {
    const afm::Scene scene =
        load("bench_deposition_N50.json", free_base(kinked5()) + kSetBNecks + std::vector<std::string>{"time.dt_s=auto", "time.steps=100000"});
    const FreeRun r = run_free(scene);
    EXPECT_TRUE(r.dt_automatic);
    EXPECT_LT(r.dt, 2.0 / omega);
    EXPECT_EQ(r.necks_at_start, 4u);
    expect_free_bounded(r, 1e-9 * std::abs(r.e0));
  });
}

// Overdamped necks: damping ratio 5 on the normal neck spring (set A, k_n,b =
// 1e5 N/m): gamma = 5 * 2 sqrt(k m / 2) = 3.13e-7 kg/s, damping rate
// gamma * 2/m = 3.2e13 1/s, so the automatic step is 0.5/rate = 1.56e-14 s.
// Expected: completes, and the total energy only decreases, step by step
// (observed largest rise 3e-31 J against |E0| = 8.7e-19 J: round-off).
TEST_F(Extreme, OverdampedNecksOnlyLoseEnergy) {
  const double m = particle_mass();
  const double gamma = 5.0 * 2.0 * std::sqrt(1e5 * m / 2.0);
  expect_completes([&] {
    const afm::Scene scene = load("bench_deposition_N50.json",
                                  free_base(kinked5()) + std::vector<std::string>{set("necks.springs.normal.gamma_kg_s", gamma),
                                                                                  "time.dt_s=auto", "time.steps=40000"});
    const FreeRun r = run_free(scene);
    EXPECT_TRUE(r.dt_automatic);
    EXPECT_EQ(r.dt, dem::estimate_time_step(scene.dem).dt_recommended_s);
    EXPECT_LT(r.dt, 2.0 / (gamma * 2.0 / m));  // inside the pure-damping limit
    EXPECT_TRUE(r.finite);
    EXPECT_LE(r.max_rise_per_step, 1e-9 * std::abs(r.e0));
    EXPECT_LT(r.e_end, r.e0);
    EXPECT_LT(r.d_max, kMaxDisplacement);
  });
}

// Zero damping everywhere (contact, substrate, necks). The five-particle tree
// floats 1 um above the substrate (far beyond the 14 nm Hamaker cut-off),
// at rest, with every distance stretched by 5e-5 (1.4 pm per neck): each
// neck starts with 1/2 k_n,b (1.4 pm)^2 = 9.8e-20 J, which then rings through
// all neck modes (speeds up to about 5 m/s). E0 = -3.2e-19 J (Hamaker wells
// of the necked pairs plus that elastic energy). Automatic step 0.3/omega =
// 5.0e-14 s for the neck sliding spring.
// Expected: completes; total energy conserved within 1 % of |E0| over 2 ns
// (observed 0.4 %, the Verlet fluctuation at omega dt = 0.3); the linear
// momentum stays zero (no external body acts).
TEST_F(Extreme, ZeroDampingConservesEnergy) {
  expect_completes([&] {
    const afm::Scene scene = load("bench_deposition_N50.json",
                                  free_base(kinked5(1.0 + 5e-5)) + all_dampings_zero() +
                                      std::vector<std::string>{"aggregate.lowest_center_z_m=1e-6", "initial_velocity_m_s=[0,0,0]",
                                                               "time.dt_s=auto", "time.steps=40000"});
    const FreeRun r = run_free(scene);
    EXPECT_EQ(r.necks_at_start, 4u);
    EXPECT_TRUE(r.finite);
    EXPECT_GT(r.v_max, 1.0);  // the necks did ring
    EXPECT_LE(r.e_max - r.e0, 0.01 * std::abs(r.e0));
    EXPECT_LE(r.e0 - r.e_min, 0.01 * std::abs(r.e0));
    EXPECT_LE(std::abs(r.e_end - r.e0), 0.01 * std::abs(r.e0));
    EXPECT_LE(r.p_max, 1e-10 * particle_mass() * r.v_max);
    std::printf("[ extreme  ] zero damping: E0 %.4g J, E in [%.4g, %.4g] J (%.3f %% of |E0|), v_max %.3g m/s\n", r.e0,
                r.e_min, r.e_max, 100.0 * std::max(r.e_max - r.e0, r.e0 - r.e_min) / std::abs(r.e0), r.v_max);
  });
}

// Hamaker constant 0, 1e-19 and 1e-17 J (particle-particle and substrate) with
// h0 = 0.1, 1 and 2 nm, on the falling five-particle tree:
// - necked (set A), at the scene's given dt = 5e-14 s, 40000 steps;
// - without necks (necks.keep_fraction = 0: contact and Hamaker only), at the
//   automatic step 1.59e-13 s, 20000 steps.
// Expected: every combination completes and is bounded (energy never above
// E0 + 1e-3 |E0|). What happens with h0 = 0.1 nm: it does NOT need a smaller
// step at these dt. Its well is 10x deeper (sphere-plane well about
// A R/(6 h0) = 2.3e-16 J for A = 1e-17 J), so particles hit the substrate and
// each other at up to 190-200 m/s. That is physical (it is what the energy
// allows), and the energy stays bounded. The Hamaker force is constant below
// h0 and adds no positive stiffness, so it does not enter the stability
// limit. (At steps close to the contact limit it does matter: see
// SmallH0AtAnAcceptedLargeStepStopsOrStaysBounded.)
TEST_F(Extreme, HamakerExtremesCompleteBounded) {
  const std::string aggregate = kinked5();
  for (const double A : {0.0, 1e-19, 1e-17}) {
    for (const double h0 : {1e-10, 1e-9, 2e-9}) {
      const std::vector<std::string> hamaker = {set("hamaker.particle.A_J", A), set("hamaker.substrate.A_J", A),
                                                set("hamaker.particle.h0_m", h0), set("hamaker.substrate.h0_m", h0)};
      for (const bool necked : {true, false}) {
        SCOPED_TRACE("A = " + num(A) + " J, h0 = " + num(h0) + " m, " + (necked ? "necked, dt 5e-14 s" : "no necks, auto dt"));
        expect_completes([&] {
          const std::vector<std::string> run =
              necked ? std::vector<std::string>{"time.steps=40000"}
                     : std::vector<std::string>{"necks.keep_fraction=0", "time.dt_s=auto", "time.steps=20000"};
          const afm::Scene scene = load("bench_deposition_N50.json", free_base(aggregate) + hamaker + run);
          const FreeRun r = run_free(scene);
          EXPECT_EQ(r.necks_at_start, necked ? 4u : 0u);
          expect_free_bounded(r, 1e-3 * std::abs(r.e0));
          if (A > 0.0 && h0 == 1e-10) {
            std::printf("[ extreme  ] A %.0e J, h0 0.1 nm, %s: dt %.3g s, v_max %.0f m/s, E0 %.3g J, max E %.3g J\n", A,
                        necked ? "necked" : "no necks", r.dt, r.v_max, r.e0, r.e_max);
          }
        });
      }
    }
  }
}

// ENGINE BUG (fails): h0 = 0.1 nm, A = 1e-17 J, contact and Hamaker only (no
// necks), at a given dt = 0.9 x the reported stability limit (1.06e-12 s, set
// by the contact sliding spring), which the engine accepts. Expected: either
// InstabilityError or a bounded run. Observed: the run completes without an
// error while the total energy rises from -9.2e-16 J to +3.9e-16 J within
// 2000 steps (1.9 ns), i.e. energy appears from nowhere (impacts at about
// 200 m/s with omega dt = 1.8 for the contact sliding spring).
// With h0 = 1 nm the same step stays bounded; with h0 = 0.1 nm the step must
// be at most about 0.7 x the reported limit (7.4e-13 s); the automatic step
// (1.59e-13 s) is fine. Cause: the instability detector
// (src/dem/simulation.cpp, Simulation::check_stability, line 148) only
// watches for non-finite values and a particle moving more than 0.1 R in one
// step (kMaxStepFraction, line 15); it does not watch the energy, although
// physics.md section 1 asks a run whose kinetic energy grows without a
// source to stop with a clear error.
TEST_F(Extreme, SmallH0AtAnAcceptedLargeStepStopsOrStaysBounded) {
  const std::vector<std::string> hamaker = {"hamaker.particle.A_J=1e-17", "hamaker.substrate.A_J=1e-17",
                                            "hamaker.particle.h0_m=1e-10", "hamaker.substrate.h0_m=1e-10",
                                            "necks.keep_fraction=0"};
  const afm::Scene probe = load("bench_deposition_N50.json", free_base(kinked5()) + hamaker + std::vector<std::string>{"time.dt_s=auto"});
  const double limit = dem::estimate_time_step(probe.dem).dt_stability_limit_s;
  ASSERT_GT(limit, 0.0);
  const double dt = 0.9 * limit;
  const afm::Scene scene = load("bench_deposition_N50.json", free_base(kinked5()) + hamaker +
                                                                 std::vector<std::string>{set("time.dt_s", dt), "time.steps=2000"});
  try {
    const FreeRun r = run_free(scene);
    expect_free_bounded(r, 1e-3 * std::abs(r.e0));
  } catch (const InstabilityError& e) {
    SUCCEED() << "stopped: " << e.what();
  }
}

// Sliding friction mu = 0 and 10 (contact.sliding.mu).
// - Without necks, the falling tree's particles touch each other through
//   frictional contacts only. Expected: completes and bounded. Tolerance
//   0.5 % of |E0|: with mu = 0 every sliding contact slips each step, and the
//   slip rule (physics.md section 3, xi = -(F_d + gamma v)/k) leaves
//   xi = -gamma v / k in the spring, whose 1/2 k xi^2 = gamma^2 v^2 / (2k) is
//   counted as potential energy although it exerts no force; it rises with
//   the sliding speed (observed +1.0e-21 J = 0.12 % of |E0|; 2e-25 J with
//   gamma_t = 0).
// - chain3_pull (tip, its necks break, then the pairs are frictional
//   contacts). Expected: completes and bounded (below 35 m/s).
TEST_F(Extreme, FrictionZeroAndTen) {
  const std::string aggregate = kinked5();
  for (const std::string mu : {"0", "10"}) {
    SCOPED_TRACE("mu = " + mu);
    expect_completes([&] {
      const afm::Scene scene = load("bench_deposition_N50.json",
                                    free_base(aggregate) + std::vector<std::string>{"contact.sliding.mu=" + mu,
                                                                                    "necks.keep_fraction=0", "time.steps=40000"});
      const FreeRun r = run_free(scene);
      EXPECT_EQ(r.necks_at_start, 0u);
      expect_free_bounded(r, 5e-3 * std::abs(r.e0));
    });
    expect_completes([&] {
      const afm::Scene scene = load("chain3_pull.json", {"contact.sliding.mu=" + mu, "time.steps=60000"});
      const TipRun r = run_tip(scene);
      expect_tip_bounded(r, scene.steps);
      EXPECT_EQ(r.result.breaks.size(), 2u);
    });
  }
}

// E_crit = 0: every neck's stored energy is >= 0 after the first step, so
// every neck breaks in the first step: the events count equals the number of
// necks at the start (2 in chain3_pull, 4 in the tree), all at t = dt.
// Expected: completes, bounded, the pairs then act as frictional contacts.
TEST_F(Extreme, ECritZeroBreaksEveryNeckInTheFirstStep) {
  expect_completes([&] {
    const afm::Scene scene = load("chain3_pull.json", {"necks.e_crit.value_J=0", "time.steps=20000"});
    const TipRun r = run_tip(scene);
    EXPECT_EQ(r.necks_at_start, 2u);
    ASSERT_EQ(r.result.breaks.size(), r.necks_at_start);
    for (const dem::NeckBreak& b : r.result.breaks) EXPECT_EQ(b.time_s, r.dt);
    expect_tip_bounded(r, scene.steps);
  });
  expect_completes([&] {
    const afm::Scene scene = load("bench_deposition_N50.json",
                                  free_base(kinked5()) + std::vector<std::string>{"necks.e_crit.value_J=0", "time.steps=20000"});
    const FreeRun r = run_free(scene);
    EXPECT_EQ(r.necks_at_start, 4u);
    ASSERT_EQ(r.breaks.size(), r.necks_at_start);
    for (const dem::NeckBreak& b : r.breaks) EXPECT_EQ(b.time_s, r.dt);
    expect_free_bounded(r, 1e-3 * std::abs(r.e0));
  });
}

// E_crit = 1e-10 J: no neck breaks. The shipped E_crit = 3e-20 J breaks both
// necks of chain3_pull within the same 40000 steps (at 0.15 and 1.2 ns, dt =
// 3.91e-14 s), so the run is long enough for the check to mean something.
TEST_F(Extreme, ECritHugeBreaksNoNeck) {
  expect_completes([&] {
    const TipRun reference = run_tip(load("chain3_pull.json", {"time.steps=40000"}));
    EXPECT_EQ(reference.result.breaks.size(), 2u);
    const afm::Scene scene = load("chain3_pull.json", {"necks.e_crit.value_J=1e-10", "time.steps=40000"});
    const TipRun r = run_tip(scene);
    EXPECT_EQ(r.necks_at_start, 2u);
    EXPECT_TRUE(r.result.breaks.empty());
    expect_tip_bounded(r, scene.steps);
  });
}

// Filter-mode cantilever with w0 dt from 1e-4 to 100 (critically damped,
// sampled every step), on a shortened single-particle pull-off (start gap
// 1 nm, dwell 1 ns, retraction to 40 nm: 88328 steps of 1.59e-13 s).
// Expected: the apparent force is finite and never larger than the largest
// |tip force|: for damping ratio 1 the impulse response w0^2 t e^{-w0 t} is
// positive with unit integral, and the exact first-order-hold filter is the
// continuous response to the piecewise-linear input, so |f| <= max |g| for any
// w0 dt. At w0 dt = 100 the apparent force follows the tip force closely
// (lag 2/w0 = 0.02 dt).
TEST_F(Extreme, CantileverFilterStaysBoundedForAnyW0Dt) {
  const std::vector<std::string> shorter = {"protocol.start_gap_m=1e-9", "protocol.dwell_s=1e-9",
                                            "protocol.final_height_m=4e-8"};
  const double dt = dem::estimate_time_step(load("single_particle_pull.json", shorter).dem).dt_recommended_s;
  for (const double w0dt : {1e-4, 1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0}) {
    SCOPED_TRACE("w0 dt = " + num(w0dt));
    expect_completes([&] {
      const nlohmann::json cantilever = {{"mode", "filter"}, {"omega0_rad_s", w0dt / dt}, {"damping_ratio", 1.0}};
      const afm::Scene scene = load("single_particle_pull.json", shorter + std::vector<std::string>{"cantilever=" + cantilever.dump()});
      ASSERT_EQ(scene.cantilever.mode, afm::CantileverMode::Filter);
      const TipRun r = run_tip(scene);
      EXPECT_NEAR(scene.cantilever.params.omega0_rad_s * r.dt, w0dt, 1e-12 * w0dt);
      expect_tip_bounded(r, scene.steps);
      ASSERT_GT(r.g_max, 1e-9);  // the tip did touch and pull (about 7.8 nN peak)
      EXPECT_LE(r.f_max, r.g_max * (1.0 + 1e-9));
      if (w0dt >= 100.0) {
        double lag = 0.0;
        for (const afm::CurveSample& c : r.result.curve) lag = std::max(lag, std::abs(c.force_apparent_N - c.force_tip_N));
        EXPECT_LE(lag, 0.05 * r.g_max);
      }
    });
  }
}

// Tip speeds 0.01 to 100 m/s (linear protocol, approach = retract speed, no
// dwell, start gap 1 nm) on the single-particle pull-off, at most 60000 steps
// (9.5 ns). Expected: completes, finite, bounded (the particle stays below
// 20 m/s even at 100 m/s: it jumps to the tip at about 10 m/s and the fast
// tip leaves it behind).
TEST_F(Extreme, TipSpeedsFromOneCentimetreToHundredMetresPerSecond) {
  for (const double v : {0.01, 0.1, 1.0, 10.0, 100.0}) {
    SCOPED_TRACE("tip speed " + num(v) + " m/s");
    expect_completes([&] {
      const std::vector<std::string> protocol = {set("protocol.approach_speed_m_s", v), set("protocol.retract_speed_m_s", v),
                                                 "protocol.start_gap_m=1e-9", "protocol.dwell_s=0"};
      const afm::Scene full = load("single_particle_pull.json", protocol);
      const std::uint64_t steps = std::min<std::uint64_t>(full.steps, 60000);
      const afm::Scene scene = load("single_particle_pull.json", protocol + std::vector<std::string>{"time.steps=" + std::to_string(steps)});
      const TipRun r = run_tip(scene);
      expect_tip_bounded(r, steps);
      ASSERT_FALSE(r.result.curve.empty());
      for (const afm::CurveSample& c : r.result.curve) {
        ASSERT_NEAR(c.tip_z_m, scene.protocol->z(c.time_s), 1e-15);
      }
    });
  }
}

// A tip that never reaches the aggregate: start gap 1 um, 10000 steps
// (1.6 ns at 1 m/s: the tip descends 1.6 nm). The gap to the probe stays far
// beyond the 14 nm Hamaker cut-off, so nothing acts on the tip.
// Expected: no error; the curve is flat: tip force and apparent force exactly
// 0 in every sample.
TEST_F(Extreme, TipThatNeverReachesTheAggregateGivesAFlatZeroCurve) {
  expect_completes([&] {
    const afm::Scene scene = load("single_particle_pull.json", {"protocol.start_gap_m=1e-6", "time.steps=10000"});
    const TipRun r = run_tip(scene);
    expect_tip_bounded(r, scene.steps);
    ASSERT_EQ(r.result.curve.size(), scene.steps + 1);
    const double probe_top = scene.dem.positions_m[scene.probe_particle].z() + kR;
    for (const afm::CurveSample& c : r.result.curve) {
      ASSERT_GT(c.tip_z_m - probe_top, 10.0 * kCutoffGap);
      ASSERT_EQ(c.force_tip_N, 0.0) << "t = " << c.time_s;
      ASSERT_EQ(c.force_apparent_N, 0.0) << "t = " << c.time_s;
    }
  });
}

// Two particles overlapping by 1 % of the diameter (centres 1.98 R apart):
// above the 0.5 % warning threshold, below the 10 % refusal default.
// Expected: read with a warning naming the overlap, and the run completes
// bounded. The pair is necked (|gap| = 0.28 nm < d_crit = 1 nm) with its neck
// compressed by 0.28 nm, storing 1/2 k_n,b (0.28 nm)^2 = 3.9e-15 J: the pair
// springs apart at up to 100 m/s, the overdamped neck (zeta = 2) brings it
// back to rest; the energy only goes down.
TEST_F(Extreme, OverlapOfOnePercentIsWarnedAndRuns) {
  const std::string pair = write_xyz("overlap1.xyz", {Vec3(0, 0, 1), Vec3(1.98, 0, 1)});
  expect_completes([&] {
    const afm::Scene scene = load("bench_deposition_N50.json", free_base(pair) + std::vector<std::string>{"time.steps=20000"});
    ASSERT_FALSE(scene.warnings.empty());
    EXPECT_NE(scene.warnings.front().find("overlap by 1 %"), std::string::npos) << scene.warnings.front();
    const FreeRun r = run_free(scene);
    EXPECT_EQ(r.necks_at_start, 1u);
    expect_free_bounded(r, 1e-3 * std::abs(r.e0));
  });
}

// Overlap by 50 % (centres 1.0 R apart): above aggregate.max_overlap_fraction
// (default 0.1). Expected: io::read_scene throws InputError naming the overlap.
TEST_F(Extreme, OverlapOfFiftyPercentIsRefused) {
  const std::string pair = write_xyz("overlap50.xyz", {Vec3(0, 0, 1), Vec3(1.0, 0, 1)});
  try {
    load("bench_deposition_N50.json", free_base(pair));
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("overlap by 50 %"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("max_overlap_fraction"), std::string::npos) << e.what();
  }
}

// A given time step above the stability limit (2x) is refused when the run is
// set up: InstabilityError naming the limit. chain3_pull (set A): limit
// 1.56e-13 s from the neck normal damping; set B necks: 1.56e-14 s.
TEST_F(Extreme, StepAboveTheStabilityLimitIsRefused) {
  for (const bool set_b : {false, true}) {
    SCOPED_TRACE(set_b ? "set B necks" : "set A necks");
    const std::vector<std::string> necks = set_b ? kSetBNecks : std::vector<std::string>{};
    const double limit = dem::estimate_time_step(load("chain3_pull.json", necks).dem).dt_stability_limit_s;
    // the pair limit of the neck normal mode, (sqrt(r^2 + 4 w^2) - r) / w^2,
    // times 0.85 / sqrt(2) for the middle particle's two necks
    const double m = particle_mass(), k = set_b ? 1e6 : 1e5, gamma = set_b ? 1.25e-6 : 1.25e-7;
    const double w = std::sqrt(2.0 * k / m), rate = 2.0 * gamma / m;
    EXPECT_NEAR(limit, (std::sqrt(rate * rate + 4 * w * w) - rate) / (w * w) * 0.85 / std::sqrt(2.0), 1e-3 * limit);
    const afm::Scene scene = load("chain3_pull.json", necks + std::vector<std::string>{set("time.dt_s", 2.0 * limit)});
    try {
      afm::Experiment experiment(scene);
      FAIL() << "expected InstabilityError";
    } catch (const InstabilityError& e) {
      EXPECT_NE(std::string(e.what()).find("stability limit"), std::string::npos) << e.what();
    }
    try {
      dem::Simulation simulation(scene.dem);
      FAIL() << "expected InstabilityError";
    } catch (const InstabilityError& e) {
      EXPECT_NE(std::string(e.what()).find("stability limit"), std::string::npos) << e.what();
    }
  }
}

// Forced to run at 10x the limit (enforce_stability_limit = false), with
// necks that cannot break (E_crit = 1 J): the run stops with InstabilityError
// within a few steps, and the message names the limit.
TEST_F(Extreme, ForcedRunAboveTheLimitStopsWithTheInstabilityError) {
  afm::Scene scene = load("chain3_pull.json", {"necks.e_crit.value_J=1", "time.steps=20000"});
  const double limit = dem::estimate_time_step(scene.dem).dt_stability_limit_s;
  scene.dem.dt_s = 10.0 * limit;
  scene.dem.enforce_stability_limit = false;
  try {
    afm::Experiment experiment(scene);
    experiment.run();
    FAIL() << "expected InstabilityError";
  } catch (const InstabilityError& e) {
    EXPECT_NE(std::string(e.what()).find("unstable"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("stability limit"), std::string::npos) << e.what();
  }
}

// The same forced run at 10x the limit on the shipped chain3_pull, whose
// necks break at E_crit = 3e-20 J. Expected: either the instability error
// (a neck that breaks with more than 10x its E_crit in one step, or a
// particle moving too far in one step), or a run whose particles stay
// bounded (below 100 m/s and within 1 um of the start).
TEST_F(Extreme, ForcedRunAboveTheLimitStopsEvenWhenNecksCanBreak) {
  afm::Scene scene = load("chain3_pull.json", {"time.steps=20000"});
  const double limit = dem::estimate_time_step(scene.dem).dt_stability_limit_s;
  scene.dem.dt_s = 10.0 * limit;
  scene.dem.enforce_stability_limit = false;
  try {
    const TipRun r = run_tip(scene);
    expect_tip_bounded(r, scene.steps);
  } catch (const InstabilityError& e) {
    EXPECT_NE(std::string(e.what()).find("stability limit"), std::string::npos) << e.what();
  }
}

// A given dt = 0.9 x the reported stability limit on chain3_pull is accepted.
// The limit accounts for the two necks of the middle particle (a bisection
// found the chain stable up to 0.64 x the pair limit; the reported limit is
// 0.60 x). Expected: the run is like the one at the automatic step (first
// neck break at about 0.15 ns, not within a few ps), or it stops with the
// instability error.
TEST_F(Extreme, AcceptedStepAboveTheTrueLimitOfANeckedChainStopsOrRunsCorrectly) {
  const TipRun reference = run_tip(load("chain3_pull.json", {"time.steps=40000"}));
  ASSERT_FALSE(reference.result.breaks.empty());
  const double first_break = reference.result.breaks.front().time_s;  // 1.5e-10 s
  const double dt = 0.9 * reference.dt_stability_limit;
  const afm::Scene scene = load("chain3_pull.json", {set("time.dt_s", dt), "time.steps=20000"});
  try {
    const TipRun r = run_tip(scene);
    ASSERT_FALSE(r.result.breaks.empty()) << "no neck broke";
    EXPECT_GT(r.result.breaks.front().time_s, 0.5 * first_break)
        << "dt = " << dt << " s was accepted but the first neck broke at " << r.result.breaks.front().time_s
        << " s instead of about " << first_break << " s (both " << r.result.breaks.size() << " necks broken by "
        << r.result.breaks.back().time_s << " s): the necks were broken by the integrator instability";
  } catch (const InstabilityError& e) {
    SUCCEED() << "stopped: " << e.what();
  }
}

// The run-time instability error names what sets the limit: on chain3_pull
// (set A) the neck normal spring and its damping together, as the set-up
// refusal does.
TEST_F(Extreme, InstabilityMessageNamesWhatSetsTheLimit) {
  afm::Scene scene = load("chain3_pull.json", {"necks.e_crit.value_J=1", "time.steps=20000"});
  const dem::TimeStepEstimate estimate = dem::estimate_time_step(scene.dem);
  ASSERT_NE(estimate.limit_source.find("neck normal spring and damping"), std::string::npos) << estimate.limit_source;
  scene.dem.dt_s = 10.0 * estimate.dt_stability_limit_s;
  scene.dem.enforce_stability_limit = false;
  try {
    afm::Experiment experiment(scene);
    experiment.run();
    FAIL() << "expected InstabilityError";
  } catch (const InstabilityError& e) {
    EXPECT_NE(std::string(e.what()).find("set by the " + estimate.limit_source), std::string::npos) << e.what();
  }
}

// A particle started deep inside the substrate (allowed here by
// aggregate.max_overlap_fraction = 1) is thrown off at the automatic step.
// The message must not advise "try dt <= X" with X the step already in use:
// it says that a smaller step is unlikely to help, points at the start, and
// the step it names to rule the step out is half the one that failed.
TEST_F(Extreme, InstabilityAtTheRecommendedStepBlamesTheStartNotTheStep) {
  const afm::Scene scene =
      load("single_particle_pull.json", {"aggregate.max_overlap_fraction=1", set("substrate.z_m", 1.5 * kR)});
  try {
    afm::Experiment experiment(scene);
    experiment.run();
    FAIL() << "expected InstabilityError";
  } catch (const InstabilityError& e) {
    const std::string message = e.what();
    const double dt = dem::estimate_time_step(scene.dem).dt_recommended_s;
    const std::size_t at = message.find("try dt <= ");
    ASSERT_NE(at, std::string::npos) << message;
    EXPECT_NEAR(std::stod(message.substr(at + 10)), 0.5 * dt, 5e-3 * dt) << message;  // printed to 3 digits
    EXPECT_NE(message.find("already at most the recommended one"), std::string::npos) << message;
    EXPECT_NE(message.find("starting positions"), std::string::npos) << message;
  }
}

}  // namespace
