#pragma once
// Readers of the scene file's parameter blocks (contact, Hamaker, necks),
// shared by every place a scene names them.
#include <string>
#include <vector>

#include "sootfit/afm/scene.hpp"
#include "sootfit/io/json_object.hpp"

namespace sootfit::io {

// {"normal": {"k_N_m", "gamma_kg_s"}, "sliding"|"rolling"|"torsion": {"k_N_m",
// "gamma_kg_s", "mu", "phi"}}; with friction == false (necks) mu and phi are
// not allowed.
dem::ContactParams read_contact(const JsonObject& block, bool friction);
// hamaker.<kind>: {"A_J", "h0_m"}, with the shared hamaker.cutoff_gap_m.
dem::HamakerLaw read_hamaker(const JsonObject& hamaker, const std::string& kind);
// necks: the neck set-up, with its counts and initial energies in summary and
// a warning for necks that would break with no load.
dem::NeckSetup read_necks(const JsonObject& block, const std::vector<dem::Vec3>& x, double radius_m,
                          std::uint64_t scene_seed, afm::NeckSummary& summary, std::vector<std::string>& warnings);
dem::Vec3 read_vector(const JsonObject& parent, const std::string& key);

}  // namespace sootfit::io
