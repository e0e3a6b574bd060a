// Reading the `ensemble` block of a fit configuration (fits/README.md).
#include <algorithm>
#include <cmath>
#include <set>

#include "sootfit/core/errors.hpp"
#include "sootfit/core/number_text.hpp"
#include "sootfit/core/resource_limits.hpp"
#include "sootfit/fit/ensemble.hpp"
#include "sootfit/fit/fit_config.hpp"
#include "sootfit/io/scene_reader.hpp"

namespace sootfit::fit {

using io::JsonObject;
using io::Range;
using nlohmann::json;

namespace {

ProbeSpec read_probe(const JsonObject& o, const std::string& key) {
  ProbeSpec p;
  p.key = o.key_path(key);
  const json& v = o.value(key);
  if (v.is_number_integer()) {
    p.kind = ProbeSpec::Kind::Index;
    p.index = static_cast<int>(o.integer(key, 0, 100000000));
    return p;
  }
  p.kind = o.string(key, {"highest", "random_top"}) == "highest" ? ProbeSpec::Kind::Highest : ProbeSpec::Kind::RandomTop;
  return p;
}

std::vector<MemberFileSpec> read_member_files(const JsonObject& block, const json& list, const FitConfig& config,
                                              const std::shared_ptr<const io::JsonSource>& source) {
  if (!list.is_array() || list.empty()) throw block.error("members", "expected a non-empty list of member objects");
  std::vector<MemberFileSpec> out;
  for (std::size_t k = 0; k < list.size(); ++k) {
    const JsonObject m(list[k], source, block.key_path("members") + "." + std::to_string(k));
    MemberFileSpec f;
    f.key = block.key_path("members") + "." + std::to_string(k);
    f.aggregate = resolve(config.path, m.string("aggregate"));
    check_input_file(m, "aggregate", f.aggregate, "aggregate file");
    f.format = m.string_or("format", "", {"", "mackowski", "vtk", "xyz"});
    if (m.has("length_unit_m")) f.length_unit_m = m.number("length_unit_m", Range::positive());
    if (m.has("necks")) {
      f.necks = resolve(config.path, m.string("necks"));
      check_input_file(m, "necks", f.necks, "neck list (particle_i,particle_j)");
    }
    if (m.has("probe")) f.probe = read_probe(m, "probe");
    if (m.has("seed")) f.seed = static_cast<std::uint64_t>(m.integer("seed", 0, INT64_MAX));
    m.finish();
    out.push_back(f);
  }
  return out;
}

GenerateSpec read_generate(const JsonObject& g) {
  GenerateSpec s;
  s.n = static_cast<int>(g.integer("n", 2, 100000000));
  if (const auto problem = limits::generator_problem(s.n)) throw g.error("n", *problem);
  s.df = g.number_or("df", s.df, Range{1.0, 3.0, true, true});
  s.kf = g.number_or("kf", s.kf, Range::positive());
  if (!std::isfinite(s.kf)) throw g.error("kf", "expected a positive, finite prefactor");
  const json& seeds = g.value("seeds");
  if (!seeds.is_array() || seeds.size() < 2) throw g.error("seeds", "expected a list of at least 2 seeds (one member each)");
  std::set<std::uint64_t> seen;
  for (const json& v : seeds) {
    if (!v.is_number_integer() || v.get<std::int64_t>() < 0)
      throw g.error("seeds", "expected non-negative integers, found " + io::echoed(v));
    const auto seed = v.get<std::uint64_t>();
    if (!seen.insert(seed).second) throw g.error("seeds", "seed " + std::to_string(seed) + " is listed twice");
    s.seeds.push_back(seed);
  }
  g.finish();
  return s;
}

afm::DepositionOptions read_deposit(const JsonObject& d) {
  afm::DepositionOptions s;
  s.speed_m_s = d.number_or("speed_m_s", s.speed_m_s, Range::non_negative());
  s.start_gap_R = d.number_or("start_gap_R", s.start_gap_R, Range::non_negative());
  s.ke_per_particle_J = d.number_or("ke_per_particle_J", s.ke_per_particle_J, Range::positive());
  s.rest_steps = static_cast<std::uint64_t>(d.integer_or("rest_steps", static_cast<std::int64_t>(s.rest_steps), 1, INT64_MAX));
  s.rest_displacement_m = d.number_or("rest_displacement_m", s.rest_displacement_m, Range::positive());
  s.max_time_s = d.number_or("max_time_s", s.max_time_s, Range::positive());
  d.finish();
  return s;
}

// What generated members depend on: the recipe, the particle radius and,
// when they are deposited, the scene whose physics drops them.
json recipe_of(const JsonObject& block, const FitConfig& config, bool deposited) {
  json recipe = {{"generate", block.value("generate")}, {"deposit", deposited ? block.value("deposit") : json(nullptr)}};
  const json* radius = io::find_dotted(config.scene_document, "particles.radius_m");
  recipe["radius_m"] = radius ? *radius : json(nullptr);
  if (deposited) recipe["scene"] = config.scene_document;
  return recipe;
}

}  // namespace

EnsembleSpec read_ensemble(const JsonObject& block, const std::shared_ptr<const io::JsonSource>& source,
                           const FitConfig& config) {
  EnsembleSpec e;
  e.enabled = true;
  if (config.residual.kind != ResidualKind::Features)
    throw InputError(config.path, "key 'ensemble'", "an ensemble is compared through the curve features: it needs \"residual\": {\"kind\": \"features\", ...}");
  const bool listed = block.has("members"), generated = block.has("generate");
  if (listed == generated)
    throw block.error(listed ? "generate" : "members",
                      "give either \"members\" (a list of aggregate files) or \"generate\" (a recipe), not " +
                          std::string(listed ? "both" : "neither"));
  std::size_t count = 0;
  if (listed) {
    e.files = read_member_files(block, block.value("members"), config, source);
    if (e.files.size() < 2) throw block.error("members", "expected at least 2 members (the geometric covariance needs two)");
    if (block.has("deposit")) throw block.error("deposit", "deposit applies to generated members only (\"generate\")");
    count = e.files.size();
  } else {
    e.generate = read_generate(block.object("generate"));
    if (const auto d = block.optional_object("deposit")) e.deposit = read_deposit(*d);
    e.recipe = recipe_of(block, config, e.deposit.has_value());
    count = e.generate->seeds.size();
  }
  e.probe = block.has("probe") ? read_probe(block, "probe") : ProbeSpec{ProbeSpec::Kind::Highest, 0, block.key_path("probe")};
  e.probe_seed = static_cast<std::uint64_t>(block.integer_or("probe_seed", 1, 0, INT64_MAX));
  const auto m = static_cast<std::int64_t>(count);
  e.min_members = static_cast<int>(block.integer_or("min_members", std::max<std::int64_t>(2, m - m / 4), 2, m));
  e.moments = block.string_or("likelihood", "gaussian", {"gaussian", "moments"}) == "moments";
  if (e.moments) {
    // The measured curves' scatter is the covariance: several curves of one
    // sample, all measured and modelled alike.
    if (config.curves.size() < 3)
      throw block.error("likelihood", "\"moments\" compares the mean of several measured curves with the ensemble's: it needs at least 3 curves (a glob in population mode), found " +
                                          std::to_string(config.curves.size()));
    for (const CurveSpec& c : config.curves) {
      if (c.scene_overrides != config.curves.front().scene_overrides || c.axis != config.curves.front().axis ||
          c.offset_parameter != config.curves.front().offset_parameter)
        throw block.error("likelihood", "\"moments\" needs curves of one sample, measured and modelled alike: " + c.file +
                                            " has other scene overrides, axis or offset than " + config.curves.front().file);
    }
  }
  block.finish();
  return e;
}

}  // namespace sootfit::fit
