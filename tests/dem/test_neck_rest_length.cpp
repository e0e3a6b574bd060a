// Where a neck rests (necks.rest_length): "as_created" necks start
// stress-free at the distance of their pair, "touching" necks rest at 2R as in
// the published model. The summary reports the largest initial neck energy,
// and necks whose E_crit that energy already reaches are warned about.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <nlohmann/json.hpp>

#include "../support/scratch.hpp"
#include "reference_sets.hpp"
#include "sootfit/afm/experiment.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/dem/neck_models.hpp"
#include "sootfit/dem/simulation.hpp"
#include "sootfit/io/run_output.hpp"
#include "sootfit/io/scene_reader.hpp"

using namespace sootfit;
using dem::Vec3;

namespace {

constexpr double R = test::kRadius;
constexpr double k = 1e5;         // N/m, every neck spring (set A)
constexpr double gap = 0.5e-9;    // m, within d_crit = 1 nm of touching

// Particle 1 at the origin, particle 0 at 2R + gap along a skewed direction
// (1, 2, 2)/3, so that neither the pair nor its contact plane is aligned with
// an axis.
const Vec3 kAxis = Vec3(1.0, 2.0, 2.0) / 3.0;
std::vector<Vec3> gapped_pair() { return {(2 * R + gap) * kAxis, Vec3::Zero()}; }

dem::NeckParams params(dem::NeckModelKind model, dem::NeckRestLength rest) {
  dem::NeckParams p;
  p.model = model;
  p.bonded = test::set_a_neck();  // connector springs use its k_n and gamma_n
  p.rest_length = rest;
  return p;
}

// Force on particle 0 and stored energy of the neck at the initial state (at
// rest; both particles turned, so that the connector springs' anchors go
// through a body frame that is not the world's).
struct Initial {
  Vec3 force_N;
  double energy_J;
};
Initial initial(dem::NeckModelKind model, dem::NeckRestLength rest) {
  dem::ParticleState s(gapped_pair());
  s.q[0] = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Vec3(0, 1, 1).normalized()));
  s.q[1] = Eigen::Quaterniond(Eigen::AngleAxisd(-1.3, Vec3::UnitX()));
  auto necks = dem::NeckModel::create(params(model, rest), {{0, 1, 1e-20}}, s, R);
  necks->add_forces(s, 0.0, {});
  return {s.f[0], necks->neck_energies_J(s)[0]};
}

// Largest displacement of either particle after 1000 steps of the pair alone
// (no contact, no Hamaker: only the neck acts).
double drift_after_1000_steps_m(dem::NeckModelKind model, dem::NeckRestLength rest) {
  dem::SimulationSpec spec;
  spec.particles = test::set_a_particles();
  spec.positions_m = gapped_pair();
  spec.necks = dem::NeckSetup{params(model, rest), {{0, 1, 1e-20}}};
  spec.dt_s = 1e-14;
  dem::Simulation sim(spec);
  sim.run(1000);
  EXPECT_TRUE(sim.breaks().empty());
  double drift = 0.0;
  for (int i = 0; i < 2; ++i) drift = std::max(drift, (sim.state().x[i] - spec.positions_m[i]).norm());
  return drift;
}

}  // namespace

// As created, the normal rest length is the pair's distance and the
// tangential springs start at zero: no force, no energy, exactly (the rest
// length is the same |d| the force is computed from). With nothing else
// acting, the pair does not move at all.
TEST(NeckRestLength, AsCreatedBondedNeckStartsStressFreeAndStaysAtRest) {
  const Initial a = initial(dem::NeckModelKind::BondedContact, dem::NeckRestLength::AsCreated);
  EXPECT_EQ(a.force_N, Vec3::Zero());
  EXPECT_EQ(a.energy_J, 0.0);
  EXPECT_LT(drift_after_1000_steps_m(dem::NeckModelKind::BondedContact, dem::NeckRestLength::AsCreated), 1e-15);
}

// Resting at 2R (the published model, and what the code did before
// rest_length existed), the neck starts stretched by the gap: the normal
// spring pulls particle 0 towards particle 1 with k_n gap = 5e-5 N and stores
// 1/2 k_n gap^2 = 1.25e-14 J (tension, so it counts towards E_crit).
TEST(NeckRestLength, TouchingBondedNeckStartsStretchedByTheGap) {
  const Initial t = initial(dem::NeckModelKind::BondedContact, dem::NeckRestLength::Touching);
  EXPECT_NEAR(t.force_N.dot(kAxis) / (-k * gap), 1.0, 1e-9);
  EXPECT_NEAR((t.force_N - t.force_N.dot(kAxis) * kAxis).norm(), 0.0, 1e-12 * k * gap);  // along the axis
  EXPECT_NEAR(t.energy_J / (0.5 * k * gap * gap), 1.0, 1e-9);
}

// Connector springs as created: the side springs rest at the pair's distance
// and the centre spring's points sit |d|/2 from each centre, so it starts at
// zero length. The anchors go through each particle's body frame and back,
// which leaves a rounding residue of a few 1e-24 m per spring (measured:
// 3.7e-19 N, 7e-43 J): force below 1e-15 N (k times 1e-20 m) and energy below
// 1e-40 J, instead of 5 k gap = 2.5e-4 N and 6.25e-14 J at rest length 2R.
// The pair (unturned in the run) stays put.
TEST(NeckRestLength, AsCreatedConnectorNeckStartsStressFreeAndStaysAtRest) {
  const Initial a = initial(dem::NeckModelKind::ConnectorSprings, dem::NeckRestLength::AsCreated);
  EXPECT_LT(a.force_N.norm(), 1e-15);
  EXPECT_LT(a.energy_J, 1e-40);
  EXPECT_LT(drift_after_1000_steps_m(dem::NeckModelKind::ConnectorSprings, dem::NeckRestLength::AsCreated), 1e-15);
}

// Connector springs resting at 2R: each of the four side springs is
// stretched by the gap and the centre spring (rest length 0, points at R
// from each centre) has length gap, all along the axis: force 5 k gap, energy
// 5/2 k gap^2.
TEST(NeckRestLength, TouchingConnectorNeckStartsStretchedByTheGap) {
  const Initial t = initial(dem::NeckModelKind::ConnectorSprings, dem::NeckRestLength::Touching);
  EXPECT_NEAR(t.force_N.dot(kAxis) / (-5 * k * gap), 1.0, 1e-9);
  EXPECT_NEAR((t.force_N - t.force_N.dot(kAxis) * kAxis).norm(), 0.0, 1e-9 * k * gap);
  EXPECT_NEAR(t.energy_J / (2.5 * k * gap * gap), 1.0, 1e-9);
}

namespace {

// Scenes of three particles on the x axis (nm): 1 and 0 touch exactly, 2 is
// 0.5 nm from touching 0. Two necks, set A springs, no tip: a plain DEM run.
class NeckRestLengthScene : public ::testing::Test {
 protected:
  void SetUp() override { test::write_text(scratch_ / "three.xyz", "x,y,z\n0,0,0\n-28,0,0\n28.5,0,0\n"); }

  static nlohmann::json scene(const std::string& rest_length) {
    nlohmann::json necks = {{"springs", {{"normal", {{"k_N_m", k}}}}}};
    if (!rest_length.empty()) necks["rest_length"] = rest_length;
    return {{"particles", {{"radius_m", R}, {"density_kg_m3", 1700.0}}},
            {"aggregate", {{"file", "three.xyz"}, {"format", "xyz"}, {"length_unit_m", 1e-9}}},
            {"necks", necks},
            {"time", {{"steps", 10}, {"dt_s", 1e-14}}}};
  }

  afm::Scene read(const nlohmann::json& s) const {
    const auto file = scratch_ / "scene.json";
    test::write_text(file, s.dump(2));
    return io::read_scene(file.string());
  }

  const test::ScratchDir scratch_{"neck_rest_length"};
};

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

// summary.json "necks": max_initial_energy_J is 1/2 k gap^2 = 1.25e-14 J of
// the gapped neck with "touching" (the touching neck stores ~0), and exactly
// 0 with "as_created" (also the default, no key).
TEST_F(NeckRestLengthScene, SummaryReportsTheLargestInitialNeckEnergy) {
  for (const std::string rest : {"touching", "as_created", ""}) {
    const afm::Scene s = read(scene(rest));
    afm::Experiment experiment(s);
    const afm::ExperimentResult result = experiment.run();
    const nlohmann::json necks = io::run_summary(s, experiment, result)["necks"];
    EXPECT_EQ(necks["kept"], 2) << rest;
    EXPECT_EQ(necks["rest_length"], rest.empty() ? "as_created" : rest);
    if (rest == "touching") {
      EXPECT_NEAR(necks["max_initial_energy_J"].get<double>() / (0.5 * k * gap * gap), 1.0, 1e-6);
    } else {
      EXPECT_EQ(necks["max_initial_energy_J"].get<double>(), 0.0) << rest;
    }
  }
}

// An explicit necks.list keeps exactly the pairs it names: summary.json then
// reports the selection and no dropped loop-closing pairs (there are none to
// drop), while a forest selection reports its count (0 here: no loop).
TEST_F(NeckRestLengthScene, AnExplicitListReportsNoDroppedLoopClosingPairs) {
  nlohmann::json listed = scene("");
  listed["necks"]["list"] = {{0, 1}, {0, 2}};
  for (const nlohmann::json& s : {listed, scene("")}) {
    const afm::Scene sc = read(s);
    afm::Experiment experiment(sc);
    const afm::ExperimentResult result = experiment.run();
    const nlohmann::json necks = io::run_summary(sc, experiment, result)["necks"];
    const bool list = s["necks"].contains("list");
    EXPECT_EQ(necks["selection"], list ? "list" : "forest");
    EXPECT_EQ(necks.contains("dropped_loop_closing"), !list);
    EXPECT_EQ(necks["kept"], 2);
  }
}

// E_crit = 1e-20 J, as a constant or as normal draws (stddev 1e-21 J), lies
// below the gapped neck's 1.25e-14 J at rest length 2R and above the touching
// neck's ~0: one of the two necks would break with no load. As created, none.
TEST_F(NeckRestLengthScene, ECritBelowAnInitialEnergyIsWarnedWithTheCount) {
  const nlohmann::json constant = {{"distribution", "constant"}, {"value_J", 1e-20}};
  const nlohmann::json normal = {{"distribution", "normal"}, {"mean_J", 1e-20}, {"stddev_J", 1e-21}};
  for (const nlohmann::json& e_crit : {constant, normal}) {
    nlohmann::json touching = scene("touching");
    touching["necks"]["e_crit"] = e_crit;
    const afm::Scene t = read(touching);
    EXPECT_EQ(t.neck_summary.overstressed_at_start, 1);
    ASSERT_EQ(t.warnings.size(), 1u) << e_crit.dump();
    EXPECT_TRUE(contains(t.warnings[0], "1 of 2 necks would break with no load")) << t.warnings[0];
    EXPECT_TRUE(contains(t.warnings[0], "rest_length \"as_created\"")) << t.warnings[0];
    EXPECT_TRUE(contains(t.warnings[0], "raise necks.e_crit")) << t.warnings[0];

    nlohmann::json as_created = scene("as_created");
    as_created["necks"]["e_crit"] = e_crit;
    const afm::Scene a = read(as_created);
    EXPECT_EQ(a.neck_summary.overstressed_at_start, 0);
    EXPECT_TRUE(a.warnings.empty()) << a.warnings.front();
  }
}

// A value other than the two is an InputError naming the key and both values.
TEST_F(NeckRestLengthScene, UnknownValueIsAnInputErrorNamingTheChoices) {
  try {
    read(scene("stretched"));
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_TRUE(contains(message, "key 'necks.rest_length'")) << message;
    EXPECT_TRUE(contains(message, "\"as_created\"")) << message;
    EXPECT_TRUE(contains(message, "\"touching\"")) << message;
    EXPECT_TRUE(contains(message, "\"stretched\"")) << message;
  }
}
