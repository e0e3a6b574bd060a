// Hardening of the readers (suite `StrictInput`, issue 17): JSON that is
// syntactically valid but not acceptable (nesting 60 000 levels deep, a key
// given twice, a NUL byte with text after it, a number beyond double range),
// echoed values cut to 200 characters, scene values whose derived numbers
// overflow (a stiffness of 1e308 N/m, a damping of 1e300 kg/s), absurd
// positions, particles inside the substrate, unknown units in an xyz header,
// a folder given for a file. Each must be one InputError naming the file, the
// line or key, and what is expected; a value is never echoed whole.
#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../support/scratch.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/core/message_text.hpp"
#include "sootfit/io/aggregate_io.hpp"
#include "sootfit/io/json_text.hpp"
#include "sootfit/io/measured_curve.hpp"
#include "sootfit/io/scene_reader.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using sootfit::InputError;
using sootfit::io::read_scene;
using sootfit::io::SceneOverride;
using sootfit::test::ScratchDir;
using sootfit::test::write_text;

constexpr double kR = 14e-9;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// One particle on a substrate (centre at z = R: touching it), a sphere tip
// above it, a short linear pull: the scene is valid as it stands.
json particle_on_substrate() {
  return json{
      {"particles", {{"radius_m", kR}, {"density_kg_m3", 1700.0}}},
      {"aggregate", {{"file", "one.xyz"}, {"format", "xyz"}, {"length_unit_m", kR}}},
      {"contact", {{"normal", {{"k_N_m", 1e4}, {"gamma_kg_s", 5e-9}}}}},
      {"substrate", {{"z_m", 0.0}, {"contact", {{"normal", {{"k_N_m", 1e4}, {"gamma_kg_s", 5e-9}}}}}}},
      {"tip", {{"shape", "sphere"}, {"radius_m", 2e-8}}},
      {"protocol", {{"profile", "linear"}, {"approach_speed_m_s", 1.0}, {"indentation_m", 1e-9}}},
      {"time", {{"steps", 100}}},
  };
}

class StrictInput : public ::testing::Test {
 protected:
  StrictInput() : dir_("strict_input") { write_text(dir_ / "one.xyz", "x,y,z\n0,0,1\n"); }

  // Writes the scene text and returns the InputError message of reading it
  // (a failure if it reads).
  std::string scene_error(const std::string& text, const std::vector<SceneOverride>& overrides = {}) {
    const std::string path = (dir_ / "scene.json").string();
    write_text(path, text);
    try {
      read_scene(path, overrides);
    } catch (const InputError& e) {
      return e.what();
    }
    ADD_FAILURE() << "the scene was read without an error";
    return "";
  }
  std::string scene_path() const { return (dir_ / "scene.json").string(); }

  ScratchDir dir_;
};

TEST(MessageText, CutsLongValuesAndCountsWhatIsLeftOut) {
  EXPECT_EQ(sootfit::truncate_for_message("short"), "short");
  const std::string cut = sootfit::truncate_for_message(std::string(1000000, 'x'));
  EXPECT_EQ(cut, std::string(200, 'x') + "... (999800 more characters)");
}

// 60 000 levels used to crash the reader (SIGSEGV) while it printed the value
// for its message; now the nesting is refused at the line where it goes
// beyond 256 levels, in a short message.
TEST_F(StrictInput, RefusesDeepNestingAtItsLine) {
  json scene = particle_on_substrate();
  std::string text = scene.dump(2);
  const std::string deep = std::string(60000, '[') + "1" + std::string(60000, ']');
  const std::string key = "\"density_kg_m3\": 1700.0";
  ASSERT_TRUE(contains(text, key));
  const std::size_t at = text.find(key);
  const std::string line = std::to_string(1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
  text.replace(at, key.size(), "\"density_kg_m3\": " + deep);
  const std::string message = scene_error(text);
  EXPECT_TRUE(contains(message, scene_path() + ": line " + line + ": nested more than 256 levels deep"))
      << message.substr(0, 500);
  EXPECT_LT(message.size(), 400u);
  // And 256 levels (the scene's own two, and 254) are JSON like any other
  // (refused here as not a number, briefly).
  const std::string at_limit = std::string(254, '[') + "1" + std::string(254, ']');
  text = scene.dump(2);
  text.replace(text.find(key), key.size(), "\"density_kg_m3\": " + at_limit);
  const std::string refused = scene_error(text);
  EXPECT_TRUE(contains(refused, "key 'particles.density_kg_m3'") && contains(refused, "more characters)")) << refused;
  EXPECT_LT(refused.size(), 500u);
}

TEST_F(StrictInput, RefusesDeepNestingInASetValue) {
  EXPECT_THROW(SceneOverride::parse("contact.normal.k_N_m=" + std::string(1000, '[') + std::string(1000, ']')), InputError);
}

TEST_F(StrictInput, RefusesADuplicateKeyNamingItAndItsLine) {
  const std::string text = "{\n  \"seed\": 1,\n  \"particles\": {\"radius_m\": 1e-8, \"radius_m\": 2e-8}\n}\n";
  const std::string message = scene_error(text);
  EXPECT_TRUE(contains(message, scene_path() + ": line 3: the key \"radius_m\" appears twice")) << message;
  // The same key in two objects is not a duplicate.
  const std::string nested = particle_on_substrate().dump(2);
  EXPECT_NO_THROW(sootfit::io::parse_json_text(nested, "scene"));
}

// nlohmann's parser stops at a NUL byte; what follows it must not be ignored.
TEST_F(StrictInput, RefusesANulByteAndTrailingText) {
  const std::string text = particle_on_substrate().dump(2);
  std::string message = scene_error(text + std::string(1, '\0') + "{\"seed\": 2}");
  EXPECT_TRUE(contains(message, "NUL byte")) << message;
  message = scene_error(text + "\n{\"seed\": 2}\n");
  EXPECT_TRUE(contains(message, "not valid JSON")) << message;
  EXPECT_TRUE(contains(message, ": line " + std::to_string(1 + std::count(text.begin(), text.end(), '\n') + 1) + ":"))
      << message;
}

TEST_F(StrictInput, NumberBeyondDoubleRangeNamesItsLine) {
  const std::string message = scene_error("{\n  \"seed\": 1,\n  \"particles\": {\n    \"radius_m\": 1e309\n  }\n}\n");
  EXPECT_TRUE(contains(message, scene_path() + ": line 4: not valid JSON")) << message;
  EXPECT_TRUE(contains(message, "1e309")) << message;
}

// A 1 MB string where a number belongs, and a 1 MB unknown key.
TEST_F(StrictInput, EchoedValuesAreCutTo200Characters) {
  json scene = particle_on_substrate();
  scene["particles"]["density_kg_m3"] = std::string(1 << 20, 'a');
  std::string message = scene_error(scene.dump());
  EXPECT_TRUE(contains(message, "key 'particles.density_kg_m3'")) << message.substr(0, 400);
  EXPECT_TRUE(contains(message, "more characters)")) << message.substr(0, 400);
  EXPECT_LT(message.size(), 600u);

  scene = particle_on_substrate();
  scene["particles"][std::string(1 << 20, 'k')] = 1;
  message = scene_error(scene.dump());
  EXPECT_TRUE(contains(message, "unknown key")) << message.substr(0, 400);
  EXPECT_LT(message.size(), 800u);
}

// 5 MB header lines: the message quotes at most 200 characters of them.
TEST_F(StrictInput, LongHeaderLinesAreCutInMessages) {
  const std::string csv = (dir_ / "long.csv").string();
  write_text(csv, std::string(5 << 20, 'h') + "\n1,2\n");
  try {
    sootfit::io::read_measured_curve(csv);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_LT(std::string(e.what()).size(), 600u) << std::string(e.what()).substr(0, 600);
  }
  const std::string xyz = (dir_ / "long.xyz").string();
  write_text(xyz, std::string(5 << 20, 'x') + "\n1,2,3\n");
  try {
    sootfit::io::read_aggregate(xyz, sootfit::io::AggregateFormat::Xyz, 1.0);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_LT(std::string(e.what()).size(), 600u) << std::string(e.what()).substr(0, 600);
  }
}

TEST_F(StrictInput, RefusesAnUnknownUnitInAnXyzHeader) {
  const std::string xyz = (dir_ / "furlong.xyz").string();
  write_text(xyz, "x_furlong,y_furlong,z_furlong\n0,0,1\n");
  try {
    sootfit::io::read_aggregate(xyz, sootfit::io::AggregateFormat::Xyz, 1.0);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_TRUE(contains(e.what(), xyz + ": line 1: unknown length unit `furlong`")) << e.what();
  }
  write_text(xyz, "x_nm, y[um], Z(A)\n0,0,1\n");
  EXPECT_NO_THROW(sootfit::io::read_aggregate(xyz, sootfit::io::AggregateFormat::Xyz, 1.0));
}

// At 1e308 N/m the angular frequency overflows to infinity, and the stability
// check compared with NaN and passed: the run completed.
TEST_F(StrictInput, RefusesAStiffnessWhoseFrequencyOverflowsNamingTheKey) {
  const std::string text = particle_on_substrate().dump(2);
  std::string message = scene_error(text, {SceneOverride::parse("contact.normal.k_N_m=1e308")});
  EXPECT_TRUE(contains(message, "key 'contact.normal.k_N_m' (given on the command line)")) << message;
  EXPECT_TRUE(contains(message, "angular frequency")) << message;
  message = scene_error(text, {SceneOverride::parse("substrate.contact.normal.gamma_kg_s=1e300")});
  EXPECT_TRUE(contains(message, "key 'substrate.contact.normal.gamma_kg_s'")) << message;
  EXPECT_TRUE(contains(message, "damping rate")) << message;
  EXPECT_FALSE(contains(message, "dt <= 0")) << message;
}

// The automatic step with a huge duration: the counts are printed as numbers
// ("6.3e+22 steps of 1.6e-13 s"), not "inf steps of 0.000000 s".
TEST_F(StrictInput, LongRunAtTheAutomaticStepPrintsReadableNumbers) {
  json scene = particle_on_substrate();
  scene["time"] = {{"duration_s", 1e10}};
  const std::string message = scene_error(scene.dump(2));
  EXPECT_TRUE(contains(message, "key 'time.duration_s'")) << message;
  EXPECT_TRUE(contains(message, "e+22 steps of ") && contains(message, "e-13 s (the automatic time step)")) << message;
  EXPECT_FALSE(contains(message, "0.000000")) << message;
  EXPECT_FALSE(contains(message, "inf steps")) << message;
}

TEST_F(StrictInput, RefusesAbsurdPositionsWithTheirRange) {
  const std::string text = particle_on_substrate().dump(2);
  for (const std::string key : {"substrate.z_m", "protocol.start_gap_m", "protocol.indentation_m"}) {
    const std::string message = scene_error(text, {SceneOverride::parse(key + "=1e308")});
    EXPECT_TRUE(contains(message, "key '" + key + "'")) << message;
    EXPECT_TRUE(contains(message, "in [-1, 1]")) << message;
  }
}

// Half inside the substrate: refused beyond aggregate.max_overlap_fraction
// (10 % of the diameter by default), a warning above 0.5 %.
TEST_F(StrictInput, ParticlesInsideTheSubstrateAreRefusedOrWarned) {
  const std::string text = particle_on_substrate().dump(2);
  const std::string message = scene_error(text, {SceneOverride::parse("substrate.z_m=1.4e-8")});
  EXPECT_TRUE(contains(message, "key 'substrate.z_m'")) << message;
  EXPECT_TRUE(contains(message, "overlaps the substrate")) << message;
  EXPECT_TRUE(contains(message, "50 % of its diameter")) << message;

  write_text(scene_path(), text);
  const sootfit::afm::Scene slight = read_scene(scene_path(), {SceneOverride::parse("substrate.z_m=1.4e-9")});
  ASSERT_EQ(slight.warnings.size(), 1u);
  EXPECT_TRUE(contains(slight.warnings[0], "overlaps the substrate")) << slight.warnings[0];
  EXPECT_NO_THROW(read_scene(scene_path()));  // touching it is fine
}

TEST_F(StrictInput, AFolderGivenForASceneIsCalledAFolder) {
  try {
    read_scene(dir_.path().string());
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_TRUE(contains(e.what(), "is a directory; expected a JSON file")) << e.what();
  }
}

}  // namespace
