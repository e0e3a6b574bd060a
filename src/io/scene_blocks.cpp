#include "sootfit/io/scene_blocks.hpp"

#include <algorithm>
#include <cmath>

#include "sootfit/core/number_text.hpp"
#include "sootfit/dem/neck_graph.hpp"

namespace sootfit::io {

using dem::Vec3;

namespace {

dem::ContactModeParams read_mode(const JsonObject& m, bool friction) {
  dem::ContactModeParams p;
  p.k = m.number("k_N_m", Range::non_negative());
  p.gamma = m.number_or("gamma_kg_s", 0.0, Range::non_negative());
  if (friction) {
    p.mu = m.number("mu", Range::non_negative());
    p.phi = m.number_or("phi", 1.0, Range::fraction());
  }
  m.finish();
  return p;
}

dem::NeckRestLength read_rest_length(const JsonObject& block, afm::NeckSummary& summary) {
  summary.rest_length = block.string_or("rest_length", "as_created", {"as_created", "touching"});
  return summary.rest_length == "touching" ? dem::NeckRestLength::Touching : dem::NeckRestLength::AsCreated;
}

dem::ECritSpec read_e_crit(const JsonObject& block, std::uint64_t scene_seed) {
  dem::ECritSpec e_crit;
  e_crit.value_J = INFINITY;  // no e_crit block: necks never break
  if (const auto e = block.optional_object("e_crit")) {
    const std::string dist = e->string_or("distribution", "constant", {"constant", "normal"});
    if (dist == "constant") {
      e_crit.value_J = e->number("value_J", Range::non_negative());
    } else {
      e_crit.kind = dem::ECritSpec::Kind::Normal;
      e_crit.value_J = e->number("mean_J", Range::positive());
      e_crit.stddev_J = e->number("stddev_J", Range::non_negative());
      e_crit.seed = static_cast<std::uint64_t>(e->integer_or("seed", static_cast<std::int64_t>(scene_seed), 0, INT64_MAX));
    }
    e->finish();
  }
  return e_crit;
}

// The stored energy of each neck before anything moves: its largest goes to
// the summary, and a neck whose E_crit it already reaches breaks in the first
// step with no load, which the warning says.
void check_initial_energies(const dem::NeckSetup& setup, const std::vector<Vec3>& x, double radius_m,
                            afm::NeckSummary& summary, std::vector<std::string>& warnings) {
  const std::vector<double> e0_J = dem::initial_neck_energies_J(setup.params, setup.necks, x, radius_m);
  summary.max_initial_energy_J = e0_J.empty() ? 0.0 : *std::max_element(e0_J.begin(), e0_J.end());
  int overstressed = 0;
  for (std::size_t k = 0; k < e0_J.size(); ++k) overstressed += e0_J[k] >= setup.necks[k].e_crit_J ? 1 : 0;
  summary.overstressed_at_start = overstressed;
  if (overstressed == 0) return;
  const bool touching = setup.params.rest_length == dem::NeckRestLength::Touching;
  warnings.push_back(std::to_string(overstressed) + " of " + std::to_string(e0_J.size()) +
                     " necks would break with no load, in the first step: their E_crit is at most their initial "
                     "stored energy (largest " + number_text(summary.max_initial_energy_J, 3) + " J" +
                     (touching ? ", from necks.rest_length \"touching\"); use necks.rest_length \"as_created\" "
                                 "(necks start stress-free) or raise necks.e_crit"
                               : "); raise necks.e_crit above it"));
}

}  // namespace

dem::ContactParams read_contact(const JsonObject& block, bool friction) {
  dem::ContactParams p;
  const JsonObject normal = block.object("normal");
  p.k_n = normal.number("k_N_m", Range::positive());
  p.gamma_n = normal.number_or("gamma_kg_s", 0.0, Range::non_negative());
  normal.finish();
  if (const auto m = block.optional_object("sliding")) p.sliding = read_mode(*m, friction);
  if (const auto m = block.optional_object("rolling")) p.rolling = read_mode(*m, friction);
  if (const auto m = block.optional_object("torsion")) p.torsion = read_mode(*m, friction);
  block.finish();
  return p;
}

dem::HamakerLaw read_hamaker(const JsonObject& hamaker, const std::string& kind) {
  dem::HamakerLaw law;
  law.cutoff_gap_m = hamaker.number("cutoff_gap_m", Range{0.0, 1e-3, true, false});
  const JsonObject o = hamaker.object(kind);
  law.A_J = o.number("A_J", Range::non_negative());
  law.h0_m = o.number("h0_m", Range{0.0, 1e-3, true, false});
  o.finish();
  return law;
}

Vec3 read_vector(const JsonObject& parent, const std::string& key) {
  const nlohmann::json& v = parent.value(key);
  if (!v.is_array() || v.size() != 3 || !std::all_of(v.begin(), v.end(), [](const auto& e) { return e.is_number(); })) {
    throw parent.error(key, "expected three numbers [x, y, z], found " + echoed(v));
  }
  return Vec3(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
}

dem::NeckSetup read_necks(const JsonObject& block, const std::vector<Vec3>& x, double radius_m,
                          std::uint64_t scene_seed, afm::NeckSummary& summary, std::vector<std::string>& warnings) {
  dem::NeckSetup setup;
  const std::string model = block.string_or("model", "bonded_contact", {"bonded_contact", "connector_springs"});
  setup.params.model = model == "bonded_contact" ? dem::NeckModelKind::BondedContact
                                                 : dem::NeckModelKind::ConnectorSprings;
  setup.params.rest_length = read_rest_length(block, summary);
  if (setup.params.model == dem::NeckModelKind::BondedContact) {
    setup.params.bonded = read_contact(block.object("springs"), false);
  } else {
    const JsonObject s = block.object("springs");
    setup.params.bonded.k_n = s.number("k_N_m", Range::positive());
    setup.params.bonded.gamma_n = s.number_or("gamma_kg_s", 0.0, Range::non_negative());
    s.finish();
  }

  const double d_crit = block.number_or("d_crit_m", 1e-9, Range{0.0, 1e-3, true, false});
  const dem::NeckGraph graph = dem::build_neck_graph(x, radius_m, d_crit);
  summary.in_forest = static_cast<int>(graph.pairs.size());
  summary.dropped_loop_closing = graph.dropped_loop_closing;
  summary.candidates = summary.in_forest + summary.dropped_loop_closing;

  std::vector<dem::PairIndex> pairs;
  if (block.has("list")) {
    if (block.has("keep_fraction")) throw block.error("keep_fraction", "give either keep_fraction or list, not both");
    const nlohmann::json& list = block.value("list");
    if (!list.is_array()) throw block.error("list", "expected a list of particle index pairs [[i, j], ...]");
    const auto n = static_cast<std::int64_t>(x.size());
    for (const auto& entry : list) {
      if (!entry.is_array() || entry.size() != 2 || !entry[0].is_number_integer() || !entry[1].is_number_integer() ||
          entry[0].get<std::int64_t>() < 0 || entry[1].get<std::int64_t>() < 0 || entry[0].get<std::int64_t>() >= n ||
          entry[1].get<std::int64_t>() >= n || entry[0] == entry[1]) {
        throw block.error("list", "expected pairs of distinct particle indices in [0, " + std::to_string(n - 1) +
                                      "], found " + echoed(entry));
      }
      const int i = entry[0].get<int>(), j = entry[1].get<int>();
      const double gap = (x[i] - x[j]).norm() - 2.0 * radius_m;
      if (std::abs(gap) >= d_crit) {
        throw block.error("list", "particles " + echoed(entry) + " do not touch (gap " + number_text(gap * 1e9) +
                                      " nm, d_crit " + number_text(d_crit * 1e9) + " nm)");
      }
      pairs.emplace_back(std::min(i, j), std::max(i, j));
    }
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    summary.from_list = true;
    summary.dropped_loop_closing = 0;
  } else {
    const double fraction = block.number_or("keep_fraction", 1.0, Range::fraction());
    const auto seed = static_cast<std::uint64_t>(block.integer_or("selection_seed", static_cast<std::int64_t>(scene_seed), 0, INT64_MAX));
    pairs = dem::keep_fraction(graph.pairs, fraction, seed);
  }
  summary.kept = static_cast<int>(pairs.size());

  setup.necks = dem::make_necks(pairs, read_e_crit(block, scene_seed));
  block.finish();
  check_initial_energies(setup, x, radius_m, summary, warnings);
  return setup;
}

}  // namespace sootfit::io
