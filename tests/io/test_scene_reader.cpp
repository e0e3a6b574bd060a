// Scene reader: a minimal valid scene lands in the right fields, every bad
// input is one InputError naming the file, the dotted key, the line and what
// was expected, --set overrides, and every shipped scene reads.
#include "sootfit/io/scene_reader.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../support/scratch.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/dem/time_step.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using sootfit::InputError;
using sootfit::io::read_scene;
using sootfit::io::SceneOverride;
using sootfit::test::slurp;

constexpr double kR = 14e-9;

// A straight chain of three touching particles on the substrate, in units of R.
constexpr const char* kChain3 = "x,y,z\n0,0,1\n2,0,1\n4,0,1\n";

// The smallest scene that exercises particles, aggregate, contact, necks, tip,
// protocol and time. Keys are dumped in alphabetical order (nlohmann::json).
json minimal_scene() {
  return json{
      {"particles", {{"radius_m", kR}, {"density_kg_m3", 1700.0}}},
      {"aggregate", {{"file", "chain3.xyz"}, {"format", "xyz"}, {"length_unit_m", kR}}},
      {"contact", {{"normal", {{"k_N_m", 1e4}, {"gamma_kg_s", 5e-9}}}}},
      {"necks", {{"springs", {{"normal", {{"k_N_m", 1e5}}}}}}},
      {"tip", {{"shape", "sphere"}, {"radius_m", 2e-8}}},
      {"protocol",
       {{"profile", "linear"},
        {"probe_particle", 2},
        {"start_gap_m", 3e-9},
        {"approach_speed_m_s", 1.0},
        {"indentation_m", 1e-9}}},
      {"time", {{"steps", 1000}}},
  };
}

// 1-based line of the first line of `text` containing `needle`; 0 if none.
int line_containing(const std::string& text, const std::string& needle) {
  const std::size_t at = text.find(needle);
  if (at == std::string::npos) return 0;
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
}

class SceneReader : public ::testing::Test {
 protected:
  void SetUp() override { write_file("chain3.xyz", kChain3); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  std::string write_file(const std::string& name, const std::string& content) const {
    sootfit::test::write_text(path(name), content);
    return path(name);
  }

  // Writes the scene (pretty-printed, one key a line) and returns its path.
  std::string write_scene(const json& scene, const std::string& name = "scene.json") {
    text_ = scene.dump(2) + "\n";
    return write_file(name, text_);
  }

  // Reads the scene and returns the message of the InputError it must throw.
  std::string error_of(const json& scene, const std::vector<SceneOverride>& overrides = {}) {
    const std::string file = write_scene(scene);
    try {
      read_scene(file, overrides);
    } catch (const InputError& e) {
      return e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << "expected sootfit::InputError, got another exception: " << e.what();
      return e.what();
    }
    ADD_FAILURE() << "expected sootfit::InputError, the scene was read without error:\n" << text_;
    return "";
  }

  // The message names the scene file, the dotted key and the given line.
  void expect_names(const std::string& message, const std::string& dotted_key, int line) const {
    EXPECT_NE(message.find(path("scene.json")), std::string::npos) << message;
    EXPECT_NE(message.find("key '" + dotted_key + "'"), std::string::npos) << message;
    ASSERT_GT(line, 0) << "test set-up: line not found";
    EXPECT_NE(message.find("(line " + std::to_string(line) + ")"), std::string::npos)
        << message << "\nexpected line " << line << " of:\n" << text_;
  }

  const sootfit::test::ScratchDir scratch_{"scene_reader"};
  const fs::path& dir_ = scratch_.path();
  std::string text_;  // the last scene written
};

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// ---------------------------------------------------------------------------
// The minimal valid scene

TEST_F(SceneReader, MinimalSceneLandsInTheRightFields) {
  const sootfit::afm::Scene scene = read_scene(write_scene(minimal_scene()));
  EXPECT_EQ(scene.path, path("scene.json"));
  EXPECT_TRUE(scene.warnings.empty());
  EXPECT_EQ(scene.seed, 1u);  // default
  EXPECT_EQ(scene.dem.particles.radius_m, kR);
  EXPECT_EQ(scene.dem.particles.density_kg_m3, 1700.0);

  // Positions: the xyz file in units of R.
  ASSERT_EQ(scene.dem.positions_m.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(scene.dem.positions_m[i].x(), 2.0 * i * kR);
    EXPECT_DOUBLE_EQ(scene.dem.positions_m[i].y(), 0.0);
    EXPECT_DOUBLE_EQ(scene.dem.positions_m[i].z(), kR);
  }
  EXPECT_TRUE(scene.dem.velocities_m_s.empty());

  // Contact: normal only, the other modes absent (stiffness 0).
  ASSERT_TRUE(scene.dem.contact.has_value());
  EXPECT_EQ(scene.dem.contact->k_n, 1e4);
  EXPECT_EQ(scene.dem.contact->gamma_n, 5e-9);
  EXPECT_EQ(scene.dem.contact->sliding.k, 0.0);
  EXPECT_FALSE(scene.dem.hamaker.has_value());
  EXPECT_FALSE(scene.dem.substrate.has_value());

  // Necks: the chain has two touching pairs, both kept, never breaking.
  ASSERT_TRUE(scene.dem.necks.has_value());
  EXPECT_EQ(scene.dem.necks->params.model, sootfit::dem::NeckModelKind::BondedContact);
  EXPECT_EQ(scene.dem.necks->params.bonded.k_n, 1e5);
  EXPECT_EQ(scene.dem.necks->necks.size(), 2u);
  EXPECT_EQ(scene.neck_summary.candidates, 2);
  EXPECT_EQ(scene.neck_summary.in_forest, 2);
  EXPECT_EQ(scene.neck_summary.dropped_loop_closing, 0);
  EXPECT_EQ(scene.neck_summary.kept, 2);

  // Tip and protocol: the given probe, the start a gap above its top.
  ASSERT_TRUE(scene.tip.has_value());
  EXPECT_EQ(scene.tip->geometry.shape, sootfit::afm::TipShape::Sphere);
  EXPECT_EQ(scene.tip->geometry.radius_m, 2e-8);
  EXPECT_FALSE(scene.tip->contact.has_value());
  EXPECT_FALSE(scene.tip->hamaker.has_value());
  EXPECT_EQ(scene.probe_particle, 2);
  ASSERT_TRUE(scene.protocol.has_value());
  const double probe_top = scene.dem.positions_m[2].z() + kR;
  EXPECT_DOUBLE_EQ(scene.protocol->start_z_m(), probe_top + 3e-9);
  EXPECT_DOUBLE_EQ(scene.protocol->z(0.0), probe_top + 3e-9);
  EXPECT_EQ(scene.protocol->approach_speed_m_s(), 1.0);
  // Approach 4 nm (3 nm gap + 1 nm indentation) at 1 m/s, retract to the start at 1 m/s.
  EXPECT_NEAR(scene.protocol->duration_s(), 8e-9, 1e-20);
  EXPECT_NEAR(scene.protocol->z(4e-9), probe_top - 1e-9, 1e-18);

  EXPECT_EQ(scene.cantilever.mode, sootfit::afm::CantileverMode::None);
  EXPECT_EQ(scene.steps, 1000u);
  EXPECT_EQ(scene.dem.dt_s, 0.0);  // automatic
  EXPECT_EQ(scene.output.sample_every_steps, 100u);
  EXPECT_EQ(scene.output.trajectory_every_steps, 0u);
}

TEST_F(SceneReader, OptionalBlocksLandInTheRightFields) {
  json s = minimal_scene();
  s["seed"] = 7;
  s["description"] = "test";
  s["initial_velocity_m_s"] = {0.0, 0.5, -1.0};
  s["contact"]["sliding"] = {{"k_N_m", 2e4}, {"mu", 0.3}};
  s["hamaker"] = {{"cutoff_gap_m", 5e-9},
                  {"particle", {{"A_J", 1e-19}, {"h0_m", 1e-9}}},
                  {"substrate", {{"A_J", 2e-19}, {"h0_m", 2e-9}}},
                  {"tip", {{"A_J", 1e-18}, {"h0_m", 1e-9}}}};
  s["substrate"] = {{"z_m", 1e-9}, {"contact", {{"normal", {{"k_N_m", 3e4}}}}}};
  s["necks"]["keep_fraction"] = 0.5;
  s["necks"]["e_crit"] = {{"distribution", "constant"}, {"value_J", 3e-20}};
  s["cantilever"] = {{"mode", "coupled"}, {"omega0_rad_s", 1e9}, {"quality_factor", 2.0}, {"k_c_N_m", 0.01}};
  s["time"] = {{"dt_s", 1e-14}, {"duration_s", 1e-9}, {"pair_skin_m", 2e-9}};
  s["output"] = {{"sample_every_steps", 10}, {"trajectory_every_steps", 50}};
  const sootfit::afm::Scene scene = read_scene(write_scene(s));

  EXPECT_EQ(scene.seed, 7u);
  EXPECT_EQ(scene.description, "test");
  ASSERT_EQ(scene.dem.velocities_m_s.size(), 3u);
  EXPECT_EQ(scene.dem.velocities_m_s[1].z(), -1.0);
  EXPECT_EQ(scene.dem.contact->sliding.k, 2e4);
  EXPECT_EQ(scene.dem.contact->sliding.mu, 0.3);
  EXPECT_EQ(scene.dem.contact->sliding.phi, 1.0);  // default
  ASSERT_TRUE(scene.dem.hamaker.has_value());
  EXPECT_EQ(scene.dem.hamaker->A_J, 1e-19);
  EXPECT_EQ(scene.dem.hamaker->cutoff_gap_m, 5e-9);
  ASSERT_TRUE(scene.dem.substrate.has_value());
  EXPECT_EQ(scene.dem.substrate->z_m, 1e-9);
  ASSERT_TRUE(scene.dem.substrate->contact.has_value());
  EXPECT_EQ(scene.dem.substrate->contact->k_n, 3e4);
  ASSERT_TRUE(scene.dem.substrate->hamaker.has_value());
  EXPECT_EQ(scene.dem.substrate->hamaker->A_J, 2e-19);
  EXPECT_EQ(scene.dem.substrate->hamaker->h0_m, 2e-9);
  ASSERT_TRUE(scene.tip->hamaker.has_value());
  EXPECT_EQ(scene.tip->hamaker->A_J, 1e-18);
  EXPECT_EQ(scene.tip->hamaker->cutoff_gap_m, 5e-9);
  EXPECT_EQ(scene.neck_summary.kept, 1);  // round(0.5 * 2)
  ASSERT_EQ(scene.dem.necks->necks.size(), 1u);
  EXPECT_EQ(scene.cantilever.mode, sootfit::afm::CantileverMode::Coupled);
  EXPECT_EQ(scene.cantilever.params.omega0_rad_s, 1e9);
  EXPECT_DOUBLE_EQ(scene.cantilever.params.damping_ratio, 0.25);  // 1 / (2 Q)
  EXPECT_EQ(scene.cantilever.k_c_N_m, 0.01);
  EXPECT_EQ(scene.dem.dt_s, 1e-14);
  EXPECT_EQ(scene.dem.skin_m, 2e-9);
  EXPECT_EQ(scene.steps, static_cast<std::uint64_t>(std::ceil(1e-9 / 1e-14)));
  EXPECT_EQ(scene.output.sample_every_steps, 10u);
  EXPECT_EQ(scene.output.trajectory_every_steps, 50u);
}

TEST_F(SceneReader, AutomaticTimeStepAndProtocolDurationGiveTheSteps) {
  json s = minimal_scene();
  s["time"] = {{"dt_s", "auto"}};
  const sootfit::afm::Scene scene = read_scene(write_scene(s));
  EXPECT_EQ(scene.dem.dt_s, 0.0);
  const double dt = sootfit::dem::estimate_time_step(scene.dem).dt_recommended_s;
  ASSERT_GT(dt, 0.0);
  EXPECT_EQ(scene.steps, static_cast<std::uint64_t>(std::ceil(scene.protocol->duration_s() / dt)));
}

TEST_F(SceneReader, FilterCantileverFromFrequency) {
  json s = minimal_scene();
  s["cantilever"] = {{"mode", "filter"}, {"f0_Hz", 7e7}, {"filter_every_steps", 4}};
  const sootfit::afm::Scene scene = read_scene(write_scene(s));
  EXPECT_EQ(scene.cantilever.mode, sootfit::afm::CantileverMode::Filter);
  EXPECT_DOUBLE_EQ(scene.cantilever.params.omega0_rad_s, 2.0 * std::numbers::pi * 7e7);
  EXPECT_EQ(scene.cantilever.params.damping_ratio, 1.0);
  EXPECT_EQ(scene.cantilever.filter_every_steps, 4);
}

TEST_F(SceneReader, AutoProbeIsAParticleNotCoveredFromAbove) {
  // Particle 0 lies under particle 1; particles 1 and 2 are uncovered.
  write_file("stack.xyz", "x,y,z\n0,0,1\n0,0,3\n2,0,1\n");
  json s = minimal_scene();
  s["aggregate"]["file"] = "stack.xyz";
  s["protocol"]["probe_particle"] = "auto";
  std::set<int> picked;
  for (int seed = 0; seed < 20; ++seed) {
    s["seed"] = seed;
    const sootfit::afm::Scene scene = read_scene(write_scene(s));
    EXPECT_NE(scene.probe_particle, 0) << "seed " << seed;
    picked.insert(scene.probe_particle);
    EXPECT_DOUBLE_EQ(scene.protocol->start_z_m(), scene.dem.positions_m[scene.probe_particle].z() + kR + 3e-9);
    // The same seed picks the same particle.
    EXPECT_EQ(read_scene(path("scene.json")).probe_particle, scene.probe_particle);
  }
  EXPECT_EQ(picked, (std::set<int>{1, 2}));
  // Leaving probe_particle out means "auto".
  s["protocol"].erase("probe_particle");
  EXPECT_NE(read_scene(write_scene(s)).probe_particle, 0);
}

TEST_F(SceneReader, SmoothReversalProtocol) {
  json s = minimal_scene();
  s["protocol"] = {{"profile", "smooth_reversal"}, {"probe_particle", 1}, {"speed_m_s", 1.5},
                   {"t_rev_s", 1.08e-8},           {"duration_s", 6e-8}};
  s["time"] = json::object();
  const sootfit::afm::Scene scene = read_scene(write_scene(s));
  const double start = 2.0 * kR + 2e-9;  // default start_gap_m = 2 nm
  EXPECT_DOUBLE_EQ(scene.protocol->start_z_m(), start);
  EXPECT_EQ(scene.protocol->duration_s(), 6e-8);
  EXPECT_NEAR(scene.protocol->v(1.08e-8), 0.0, 1e-15);
  EXPECT_NEAR(scene.protocol->v(0.0), 1.5 * std::tanh(-1.08), 1e-12);  // default sharpness 1e8 1/s
}

TEST_F(SceneReader, LinearProtocolByTurnaroundTime) {
  json s = minimal_scene();
  s["protocol"].erase("indentation_m");
  s["protocol"]["turnaround_s"] = 2e-9;
  s["protocol"]["dwell_s"] = 1e-9;
  s["protocol"]["retract_speed_m_s"] = 2.0;
  s["protocol"]["final_height_m"] = 5e-8;
  const sootfit::afm::Scene scene = read_scene(write_scene(s));
  const double z0 = 2.0 * kR + 3e-9;
  const double turn = z0 - 1.0 * 2e-9;
  EXPECT_DOUBLE_EQ(scene.protocol->z(2.5e-9), turn);
  EXPECT_NEAR(scene.protocol->duration_s(), 2e-9 + 1e-9 + (5e-8 - turn) / 2.0, 1e-20);
}

TEST_F(SceneReader, NeckListAndConnectorSprings) {
  json s = minimal_scene();
  s["necks"] = {{"model", "connector_springs"}, {"springs", {{"k_N_m", 1e5}}}, {"list", {{1, 2}}}};
  const sootfit::afm::Scene scene = read_scene(write_scene(s));
  EXPECT_EQ(scene.dem.necks->params.model, sootfit::dem::NeckModelKind::ConnectorSprings);
  ASSERT_EQ(scene.dem.necks->necks.size(), 1u);
  EXPECT_EQ(scene.neck_summary.kept, 1);
  EXPECT_EQ(scene.neck_summary.candidates, 2);
}

// Per-particle initial conditions from the xyz columns vx_m_s..wz_rad_s
// (SI, independent of the positions' length unit); the motion they give is
// tested in tests/afm/test_initial_conditions.cpp.
TEST_F(SceneReader, XyzColumnsGiveEachParticleItsVelocityAndSpin) {
  write_file("moving.xyz", "x,y,z,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s\n0,0,1,2.5,0,-1,0,0,1e9\n");
  json s = {{"particles", {{"radius_m", kR}, {"density_kg_m3", 1700.0}}},
            {"aggregate", {{"file", "moving.xyz"}, {"format", "xyz"}, {"length_unit_m", kR}}},
            {"time", {{"steps", 1000}, {"dt_s", 1e-13}}}};
  const sootfit::afm::Scene scene = read_scene(write_scene(s));
  ASSERT_EQ(scene.dem.velocities_m_s.size(), 1u);
  EXPECT_EQ(scene.dem.velocities_m_s[0], Eigen::Vector3d(2.5, 0.0, -1.0));
  ASSERT_EQ(scene.dem.angular_velocities_rad_s.size(), 1u);
  EXPECT_EQ(scene.dem.angular_velocities_rad_s[0], Eigen::Vector3d(0.0, 0.0, 1e9));


  // Both the file's velocities and initial_velocity_m_s: one or the other.
  s["initial_velocity_m_s"] = {0.0, 0.0, 1.0};
  EXPECT_TRUE(contains(error_of(s), "give one or the other"));
  // A column group must be complete and named as documented.
  write_file("moving.xyz", "x,y,z,vx_m_s,vy_m_s\n0,0,1,2.5,0\n");
  s.erase("initial_velocity_m_s");
  EXPECT_TRUE(contains(error_of(s), "vx_m_s,vy_m_s,vz_m_s"));
}

TEST_F(SceneReader, MackowskiCoordinatesAreInUnitsOfRByDefault) {
  write_file("two.txt", "1. 0 0 1\n1. 2 0 1\n");
  json s = minimal_scene();
  s["aggregate"] = {{"file", "two.txt"}};  // format from the extension, unit R
  s["protocol"]["probe_particle"] = 1;
  const sootfit::afm::Scene scene = read_scene(write_scene(s));
  ASSERT_EQ(scene.dem.positions_m.size(), 2u);
  EXPECT_DOUBLE_EQ(scene.dem.positions_m[1].x(), 2.0 * kR);
  EXPECT_DOUBLE_EQ(scene.dem.positions_m[1].z(), kR);
}

// The first column of a Mackowski file is the sphere radius in the file's
// unit. A file in nm (radius 14, kR = 14 nm) read with length_unit_m = 1e-9
// is the same aggregate; read with the default unit R it would be 14 times
// too large, and its radius, 14 R, says so.
TEST_F(SceneReader, MackowskiRadiusColumnMustGiveTheScenesRadius) {
  write_file("two_nm.txt", "14. 0 0 14\n14. 28 0 14\n");
  json s = minimal_scene();
  s["aggregate"] = {{"file", "two_nm.txt"}, {"length_unit_m", 1e-9}};
  s["protocol"]["probe_particle"] = 1;
  const sootfit::afm::Scene scene = read_scene(write_scene(s));
  EXPECT_NEAR(scene.dem.positions_m[1].x(), 2.0 * kR, 1e-12 * kR);

  s["aggregate"].erase("length_unit_m");
  const std::string m = error_of(s);
  expect_names(m, "aggregate.file", line_containing(text_, "\"two_nm.txt\""));
  EXPECT_TRUE(contains(m, "have the radius 1.96e-07 m (its first column x length_unit_m 1.4e-08 m), but "
                          "particles.radius_m is 1.4e-08 m")) << m;
}

TEST_F(SceneReader, AggregatePathIsRelativeToTheSceneFile) {
  fs::create_directories(dir_ / "scenes");
  fs::create_directories(dir_ / "aggregates");
  write_file("aggregates/c.xyz", kChain3);
  json s = minimal_scene();
  s["aggregate"]["file"] = "../aggregates/c.xyz";
  s["aggregate"]["center_xy"] = true;
  s["aggregate"]["lowest_center_z_m"] = 2e-8;
  const std::string file = write_scene(s, "scenes/scene.json");
  const sootfit::afm::Scene scene = read_scene(file);
  ASSERT_EQ(scene.dem.positions_m.size(), 3u);
  EXPECT_NEAR(scene.dem.positions_m[0].x(), -2.0 * kR, 1e-20);
  EXPECT_NEAR(scene.dem.positions_m[2].x(), 2.0 * kR, 1e-20);
  EXPECT_DOUBLE_EQ(scene.dem.positions_m[0].z(), 2e-8);
}

// ---------------------------------------------------------------------------
// Bad input: one InputError naming the file, the key, the line and what was expected

// `air_drag`: `{}` is air at 20 C and 1 atm; values are checked; no block, no drag.
TEST_F(SceneReader, AirDragBlock) {
  json s = minimal_scene();
  EXPECT_FALSE(read_scene(write_scene(s)).dem.air_drag.has_value());
  s["air_drag"] = json::object();
  const auto air = read_scene(write_scene(s)).dem.air_drag;
  ASSERT_TRUE(air.has_value());
  EXPECT_EQ(air->viscosity_Pa_s, 1.81e-5);
  EXPECT_EQ(air->mean_free_path_m, 6.8e-8);
  s["air_drag"] = {{"viscosity_Pa_s", 2e-5}, {"mean_free_path_m", 0.0}};
  EXPECT_EQ(read_scene(write_scene(s)).dem.air_drag->viscosity_Pa_s, 2e-5);
  s["air_drag"] = {{"viscosity_Pa_s", -1.0}};
  std::string m = error_of(s);
  EXPECT_TRUE(contains(m, "key 'air_drag.viscosity_Pa_s' (line ")) << m;
  s["air_drag"] = {{"viscosity", 1e-5}};
  m = error_of(s);
  EXPECT_TRUE(contains(m, "key 'air_drag.viscosity'")) << m;
  EXPECT_TRUE(contains(m, "unknown key")) << m;
}

TEST_F(SceneReader, UnknownTopLevelKey) {
  json s = minimal_scene();
  s["colour"] = "red";
  const std::string m = error_of(s);
  expect_names(m, "colour", line_containing(text_, "\"colour\""));
  EXPECT_TRUE(contains(m, "unknown key")) << m;
  EXPECT_TRUE(contains(m, "particles")) << "the message lists the known keys: " << m;
}

TEST_F(SceneReader, UnknownNestedKey) {
  json s = minimal_scene();
  s["contact"]["sliding"] = {{"k_N_m", 1e4}, {"mu", 1.0}, {"muu", 0.1}};
  const std::string m = error_of(s);
  expect_names(m, "contact.sliding.muu", line_containing(text_, "\"muu\""));
  EXPECT_TRUE(contains(m, "unknown key")) << m;
  EXPECT_TRUE(contains(m, "mu")) << m;
}

TEST_F(SceneReader, UnknownKeyForTheChosenVariant) {
  // A pyramid has no radius_m (only scale_m): the key is unknown, not silently ignored.
  json s = minimal_scene();
  s["tip"]["shape"] = "pyramid";
  const std::string m = error_of(s);
  expect_names(m, "tip.radius_m", line_containing(text_, "\"radius_m\": 2e-08"));
  EXPECT_TRUE(contains(m, "unknown key")) << m;
}

TEST_F(SceneReader, MissingRequiredKey) {
  json s = minimal_scene();
  s["particles"].erase("radius_m");
  const std::string m = error_of(s);
  EXPECT_TRUE(contains(m, "key 'particles.radius_m'")) << m;
  EXPECT_TRUE(contains(m, "missing required key")) << m;
  // A missing key is reported at the line of the block that lacks it (not at
  // a key of the same name in a later block, such as tip.radius_m).
  expect_names(m, "particles.radius_m", line_containing(text_, "\"particles\""));
}

TEST_F(SceneReader, LineOfAKeyWhoseParentNameAppearsEarlier) {
  // "tip" first occurs as hamaker.tip, and "contact" next as substrate.contact.
  json s = minimal_scene();
  s["hamaker"] = {{"cutoff_gap_m", 5e-9}, {"tip", {{"A_J", 1e-18}, {"h0_m", 1e-9}}}};
  s["substrate"] = {{"contact", {{"normal", {{"k_N_m", 1e4}}}}}};
  s["tip"]["contact"] = {{"normal", {{"k_N_m", -5.0}}}};
  const std::string m = error_of(s);
  EXPECT_TRUE(contains(m, "key 'tip.contact.normal.k_N_m'")) << m;
  EXPECT_TRUE(contains(m, "expected a finite number > 0, found -5.0")) << m;
  // Each part of the dotted key is looked up among the keys of its parent
  // object, so the line is the tip's spring, not substrate.contact's.
  expect_names(m, "tip.contact.normal.k_N_m", line_containing(text_, "-5.0"));
}

TEST_F(SceneReader, WrongType) {
  json s = minimal_scene();
  s["particles"]["density_kg_m3"] = "1700";
  const std::string m = error_of(s);
  expect_names(m, "particles.density_kg_m3", line_containing(text_, "\"1700\""));
  EXPECT_TRUE(contains(m, "expected a finite number > 0, found \"1700\"")) << m;
}

TEST_F(SceneReader, WrongTypeOfABlock) {
  json s = minimal_scene();
  s["contact"] = 5;
  const std::string m = error_of(s);
  expect_names(m, "contact", line_containing(text_, "\"contact\""));
  EXPECT_TRUE(contains(m, "expected a JSON object")) << m;
}

TEST_F(SceneReader, NegativeStiffness) {
  json s = minimal_scene();
  s["contact"]["normal"]["k_N_m"] = -1e4;
  const std::string m = error_of(s);
  expect_names(m, "contact.normal.k_N_m", line_containing(text_, "-10000"));
  EXPECT_TRUE(contains(m, "expected a finite number > 0")) << m;
  EXPECT_TRUE(contains(m, "-10000")) << m;
}

TEST_F(SceneReader, RadiusZero) {
  json s = minimal_scene();
  s["particles"]["radius_m"] = 0.0;
  const std::string m = error_of(s);
  expect_names(m, "particles.radius_m", line_containing(text_, "\"radius_m\": 0.0"));
  EXPECT_TRUE(contains(m, "expected a finite number in (0, 0.001], found 0")) << m;
}

TEST_F(SceneReader, KeepFractionAboveOne) {
  json s = minimal_scene();
  s["necks"]["keep_fraction"] = 1.5;
  const std::string m = error_of(s);
  expect_names(m, "necks.keep_fraction", line_containing(text_, "\"keep_fraction\""));
  EXPECT_TRUE(contains(m, "in [0, 1]")) << m;
  EXPECT_TRUE(contains(m, "1.5")) << m;
}

TEST_F(SceneReader, ChoiceOutsideTheAllowedOnes) {
  json s = minimal_scene();
  s["protocol"]["profile"] = "sine";
  const std::string m = error_of(s);
  expect_names(m, "protocol.profile", line_containing(text_, "\"sine\""));
  EXPECT_TRUE(contains(m, "\"linear\", \"smooth_reversal\"")) << m;
}

TEST_F(SceneReader, MissingAggregateFile) {
  json s = minimal_scene();
  s["aggregate"]["file"] = "no_such_file.xyz";
  const std::string m = error_of(s);
  EXPECT_TRUE(contains(m, (dir_ / "no_such_file.xyz").string())) << "names the resolved path: " << m;
  EXPECT_TRUE(contains(m, "cannot open")) << m;
  // The scene file, the key aggregate.file and its line are named, with the
  // aggregate reader's own message.
  expect_names(m, "aggregate.file", line_containing(text_, "\"no_such_file.xyz\""));
}

TEST_F(SceneReader, EmptyAggregateFile) {
  write_file("empty.xyz", "");
  json s = minimal_scene();
  s["aggregate"]["file"] = "empty.xyz";
  const std::string m = error_of(s);
  EXPECT_TRUE(contains(m, (dir_ / "empty.xyz").string())) << m;
  EXPECT_TRUE(contains(m, "line 1")) << m;
  EXPECT_TRUE(contains(m, "expected a header line")) << m;
  // As for a missing file: the scene file and the key aggregate.file are named.
  expect_names(m, "aggregate.file", line_containing(text_, "\"empty.xyz\""));
}

TEST_F(SceneReader, AggregateFileWithHeaderOnly) {
  write_file("header.xyz", "x,y,z\n");
  json s = minimal_scene();
  s["aggregate"]["file"] = "header.xyz";
  const std::string m = error_of(s);
  EXPECT_TRUE(contains(m, (dir_ / "header.xyz").string())) << m;
  EXPECT_TRUE(contains(m, "no particles found")) << m;
}

TEST_F(SceneReader, OverlapBeyondTheToleranceIsAnError) {
  write_file("overlap.xyz", "x,y,z\n0,0,1\n1,0,1\n");  // centres R apart: 50 % of the diameter
  json s = minimal_scene();
  s["aggregate"]["file"] = "overlap.xyz";
  s["protocol"]["probe_particle"] = 0;
  const std::string m = error_of(s);
  expect_names(m, "aggregate.file", line_containing(text_, "\"overlap.xyz\""));
  EXPECT_TRUE(contains(m, "particles 0 and 1")) << m;
  EXPECT_TRUE(contains(m, "overlap by 50 %")) << m;
  EXPECT_TRUE(contains(m, "aggregate.max_overlap_fraction")) << m;
}

TEST_F(SceneReader, SmallOverlapOnlyWarns) {
  write_file("overlap.xyz", "x,y,z\n0,0,1\n1.98,0,1\n");  // 1 % of the diameter
  json s = minimal_scene();
  s["aggregate"]["file"] = "overlap.xyz";
  s["protocol"]["probe_particle"] = 0;
  const sootfit::afm::Scene scene = read_scene(write_scene(s));
  ASSERT_EQ(scene.warnings.size(), 1u);
  EXPECT_TRUE(contains(scene.warnings[0], "particles 0 and 1")) << scene.warnings[0];
  EXPECT_TRUE(contains(scene.warnings[0], "overlap by 1")) << scene.warnings[0];
  // A raised tolerance accepts the 50 % overlap too.
  write_file("overlap.xyz", "x,y,z\n0,0,1\n1,0,1\n");
  s["aggregate"]["max_overlap_fraction"] = 0.6;
  EXPECT_EQ(read_scene(write_scene(s)).warnings.size(), 1u);
}

TEST_F(SceneReader, InvalidJsonNamesTheLine) {
  const std::string file = write_file("scene.json",
                                      "{\n"
                                      "  \"particles\": {\n"
                                      "    \"radius_m\": 1.4e-8,\n"
                                      "    \"density_kg_m3\": 17OO\n"
                                      "  }\n"
                                      "}\n");
  try {
    read_scene(file);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_TRUE(contains(m, file)) << m;
    EXPECT_TRUE(contains(m, "line 4")) << m;
    EXPECT_TRUE(contains(m, "not valid JSON")) << m;
  }
}

TEST_F(SceneReader, MissingSceneFile) {
  try {
    read_scene(path("nothing.json"));
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_TRUE(contains(e.what(), path("nothing.json"))) << e.what();
    EXPECT_TRUE(contains(e.what(), "cannot open")) << e.what();
  }
}

TEST_F(SceneReader, BothFrequencyAndAngularFrequency) {
  json s = minimal_scene();
  s["cantilever"] = {{"mode", "filter"}, {"f0_Hz", 7e7}, {"omega0_rad_s", 4.4e8}};
  const std::string m = error_of(s);
  expect_names(m, "cantilever.f0_Hz", line_containing(text_, "\"f0_Hz\""));
  EXPECT_TRUE(contains(m, "exactly one of f0_Hz and omega0_rad_s")) << m;
}

TEST_F(SceneReader, CoupledCantileverNeedsItsStiffness) {
  json s = minimal_scene();
  s["cantilever"] = {{"mode", "coupled"}, {"f0_Hz", 7e7}};
  const std::string m = error_of(s);
  EXPECT_TRUE(contains(m, "key 'cantilever.k_c_N_m'")) << m;
  EXPECT_TRUE(contains(m, "missing required key")) << m;
}

TEST_F(SceneReader, ProbeIndexOutOfRange) {
  json s = minimal_scene();
  s["protocol"]["probe_particle"] = 3;
  const std::string m = error_of(s);
  expect_names(m, "protocol.probe_particle", line_containing(text_, "\"probe_particle\""));
  EXPECT_TRUE(contains(m, "an integer in [0, 2], found 3")) << m;
}

TEST_F(SceneReader, TurnaroundAboveTheStart) {
  json s = minimal_scene();
  s["protocol"]["indentation_m"] = -5e-9;  // 5 nm above the probe, the start is 3 nm above
  const std::string m = error_of(s);
  expect_names(m, "protocol.indentation_m", line_containing(text_, "\"indentation_m\""));
  EXPECT_TRUE(contains(m, "above the start height")) << m;
}

TEST_F(SceneReader, NeckListOfPairsThatDoNotTouch) {
  json s = minimal_scene();
  s["necks"]["list"] = {{0, 2}};
  const std::string m = error_of(s);
  expect_names(m, "necks.list", line_containing(text_, "\"list\""));
  EXPECT_TRUE(contains(m, "do not touch")) << m;
}

TEST_F(SceneReader, TipHamakerWithoutATip) {
  json s = minimal_scene();
  s.erase("tip");
  s.erase("protocol");
  s["time"] = {{"duration_s", 1e-9}};
  s["hamaker"] = {{"cutoff_gap_m", 5e-9}, {"tip", {{"A_J", 1e-18}, {"h0_m", 1e-9}}}};
  const std::string m = error_of(s);
  expect_names(m, "hamaker.tip", line_containing(text_, "\"tip\""));
}

TEST_F(SceneReader, TipWithoutTipHamakerInAHamakerBlock) {
  // hamaker.particle and hamaker.substrate are optional parts of the hamaker
  // block, and a tip without a Hamaker attraction is a valid model.
  json s = minimal_scene();
  s["hamaker"] = {{"cutoff_gap_m", 5e-9}, {"particle", {{"A_J", 1e-19}, {"h0_m", 1e-9}}}};
  // hamaker.tip is optional like the other kinds: a tip without it feels no
  // Hamaker attraction.
  EXPECT_NO_THROW({
    const sootfit::afm::Scene scene = read_scene(write_scene(s));
    EXPECT_FALSE(scene.tip->hamaker.has_value());
  });
}

// ---------------------------------------------------------------------------
// --set overrides

TEST_F(SceneReader, OverrideParse) {
  const SceneOverride number = SceneOverride::parse("contact.normal.k_N_m=2e4");
  EXPECT_EQ(number.key, "contact.normal.k_N_m");
  ASSERT_TRUE(number.value.is_number());
  EXPECT_EQ(number.value.get<double>(), 2e4);

  const SceneOverride text = SceneOverride::parse("cantilever.mode=coupled");
  EXPECT_EQ(text.key, "cantilever.mode");
  EXPECT_EQ(text.value, json("coupled"));  // not JSON: a plain string

  EXPECT_EQ(SceneOverride::parse("aggregate.center_xy=true").value, json(true));
  EXPECT_EQ(SceneOverride::parse("time.dt_s=\"auto\"").value, json("auto"));
  EXPECT_EQ(SceneOverride::parse("initial_velocity_m_s=[0,0,-1]").value, json({0, 0, -1}));
  EXPECT_EQ(SceneOverride::parse("description=a=b").value, json("a=b"));  // split at the first '='
  EXPECT_EQ(SceneOverride::parse("seed=3").value, json(3));

  EXPECT_THROW(SceneOverride::parse("no_equals_sign"), InputError);
  EXPECT_THROW(SceneOverride::parse("=5"), InputError);
  try {
    SceneOverride::parse("k");
  } catch (const InputError& e) {
    EXPECT_TRUE(contains(e.what(), "dotted.key=value")) << e.what();
  }
}

TEST_F(SceneReader, OverrideChangesAValue) {
  const std::string file = write_scene(minimal_scene());
  const sootfit::afm::Scene scene =
      read_scene(file, {SceneOverride::parse("contact.normal.k_N_m=2e4"), SceneOverride::parse("protocol.probe_particle=0"),
                        SceneOverride::parse("time.steps=5")});
  EXPECT_EQ(scene.dem.contact->k_n, 2e4);
  EXPECT_EQ(scene.probe_particle, 0);
  EXPECT_EQ(scene.steps, 5u);
  // Overrides that add keys and whole blocks.
  const sootfit::afm::Scene added =
      read_scene(file, {SceneOverride::parse("cantilever.mode=coupled"), SceneOverride::parse("cantilever.f0_Hz=7e7"),
                        SceneOverride::parse("cantilever.k_c_N_m=0.005"), SceneOverride::parse("seed=9")});
  EXPECT_EQ(added.cantilever.mode, sootfit::afm::CantileverMode::Coupled);
  EXPECT_EQ(added.cantilever.k_c_N_m, 0.005);
  EXPECT_EQ(added.seed, 9u);
  // The file itself is unchanged.
  EXPECT_EQ(read_scene(file).dem.contact->k_n, 1e4);
}

TEST_F(SceneReader, OverrideWithATypoIsAnUnknownKey) {
  json s = minimal_scene();
  s["contact"]["sliding"] = {{"k_N_m", 1e4}, {"mu", 1.0}};
  const std::string m = error_of(s, {SceneOverride::parse("contact.sliding.muu=0.1")});
  EXPECT_TRUE(contains(m, path("scene.json"))) << m;
  EXPECT_TRUE(contains(m, "key 'contact.sliding.muu'")) << m;
  EXPECT_TRUE(contains(m, "unknown key")) << m;
  const std::string top = error_of(minimal_scene(), {SceneOverride::parse("sed=3")});
  EXPECT_TRUE(contains(top, "key 'sed'")) << top;
  EXPECT_TRUE(contains(top, "unknown key")) << top;
  // The key is not in the file, so the message gives no line of it (the
  // parent's line would point at the wrong place) but says where it came from.
  EXPECT_TRUE(contains(m, "key 'contact.sliding.muu' (given on the command line)")) << m;
  EXPECT_FALSE(contains(m, "(line ")) << m;
}

TEST_F(SceneReader, OverrideWithABadValueIsChecked) {
  const std::string m = error_of(minimal_scene(), {SceneOverride::parse("necks.keep_fraction=1.5")});
  EXPECT_TRUE(contains(m, "key 'necks.keep_fraction' (given on the command line)")) << m;
  EXPECT_TRUE(contains(m, "in [0, 1]")) << m;
  // An error below a key replaced as a whole block is the command line's too;
  // one in a key the override did not touch keeps its line.
  const std::string below =
      error_of(minimal_scene(), {{"contact", json{{"normal", {{"k_N_m", -1.0}, {"gamma_kg_s", 5e-9}}}}}});
  EXPECT_TRUE(contains(below, "key 'contact.normal.k_N_m' (given on the command line)")) << below;
  json bad_file = minimal_scene();
  bad_file["particles"]["radius_m"] = 0.0;
  const std::string from_file = error_of(bad_file, {SceneOverride::parse("seed=3")});
  EXPECT_TRUE(contains(from_file, "key 'particles.radius_m' (line ")) << from_file;
}

TEST_F(SceneReader, OverrideThroughANonObject) {
  const std::string m = error_of(minimal_scene(), {SceneOverride::parse("particles.radius_m.x=1")});
  EXPECT_TRUE(contains(m, "particles.radius_m")) << m;
  EXPECT_TRUE(contains(m, "not a JSON object")) << m;
}

// ---------------------------------------------------------------------------
// The shipped scenes

TEST_F(SceneReader, EveryShippedSceneReads) {
  const fs::path folder = fs::path(SOOTFIT_SOURCE_DIR) / "data" / "scenes";
  int count = 0;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (entry.path().extension() != ".json") continue;
    ++count;
    SCOPED_TRACE(entry.path().string());
    // Aggregates named relative to the scene must exist where the reader looks.
    const json document = json::parse(slurp(entry.path()));
    const fs::path aggregate = entry.path().parent_path() / document.at("aggregate").at("file").get<std::string>();
    EXPECT_TRUE(fs::exists(aggregate)) << aggregate;
    if (document["aggregate"]["file"].get<std::string>().find("shared/data") != std::string::npos) {
      EXPECT_EQ(fs::weakly_canonical(aggregate).parent_path(),
                fs::weakly_canonical(fs::path(SOOTFIT_SHARED_DATA_DIR) / "aggregates"));
    }
    try {
      const sootfit::afm::Scene scene = read_scene(entry.path().string());
      EXPECT_FALSE(scene.dem.positions_m.empty());
      EXPECT_GT(scene.steps, 0u);
      if (scene.tip) {
        ASSERT_TRUE(scene.protocol.has_value());
        EXPECT_GE(scene.probe_particle, 0);
        EXPECT_LT(scene.probe_particle, static_cast<int>(scene.dem.positions_m.size()));
      }
    } catch (const std::exception& e) {
      ADD_FAILURE() << e.what();
    }
  }
  EXPECT_GE(count, 7);
}

}  // namespace
