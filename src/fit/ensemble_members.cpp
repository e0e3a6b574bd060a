// Building an ensemble's members before any forward run: generated
// aggregates (made by the generator of `sootfit aggregate`, deposited by the
// code of `sootfit deposit`) cached in the fit's folder, every member's scene
// read once and its probe particle resolved.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>

#include "sootfit/afm/deposition.hpp"
#include "sootfit/core/atomic_file.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/core/number_text.hpp"
#include "sootfit/dem/aggregate_generator.hpp"
#include "sootfit/dem/random.hpp"
#include "sootfit/fit/ensemble.hpp"
#include "sootfit/fit/fit_config.hpp"
#include "sootfit/fit/forward_model.hpp"
#include "sootfit/fit/objective.hpp"
#include "sootfit/io/aggregate_io.hpp"
#include "sootfit/io/scene_reader.hpp"

namespace sootfit::fit {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// FNV-1a, 64 bits: a stable name for a recipe (std::hash is not stable across builds).
std::string recipe_hash(const std::string& text) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  char out[17];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
  return out;
}

// A neck list file: a header line, then `i,j` per line (what `sootfit deposit --necks-out` writes).
json read_neck_list(const std::string& path, const std::string& config, const std::string& key) {
  std::ifstream in(path);
  if (!in) throw InputError(config, "key '" + key + "'", "cannot read the neck list " + path);
  json pairs = json::array();
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty() || line[0] == '#' || (number == 1 && line.find_first_of("0123456789") != 0)) continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream fields(line);
    long i = -1, j = -1;
    std::string rest;
    if (!(fields >> i >> j) || (fields >> rest) || i < 0 || j < 0)
      throw InputError(path, "line " + std::to_string(number), "expected two particle indices i,j, found '" + line + "'");
    pairs.push_back({i, j});
  }
  return pairs;
}

void write_neck_list(const std::string& path, const std::vector<dem::PairIndex>& necks) {
  write_file_atomic(path, [&](std::ostream& out) {
    out << "particle_i,particle_j\n";
    for (const dem::PairIndex& p : necks) out << p.first << ',' << p.second << '\n';
  });
}

// The aggregate block of a member: its file in place of the scene's.
json aggregate_block(const std::string& file, const std::string& format, std::optional<double> unit,
                     const json& scene_block) {
  json block = {{"file", fs::absolute(file).lexically_normal().string()}};
  if (!format.empty()) block["format"] = format;
  if (unit) block["length_unit_m"] = *unit;
  for (const char* kept : {"center_xy", "lowest_center_z_m", "max_overlap_fraction"}) {
    if (scene_block.is_object() && scene_block.contains(kept)) block[kept] = scene_block[kept];
  }
  return block;
}

double number_at(const json& document, const std::string& key, double fallback) {
  const json* v = io::find_dotted(document, key);
  return v && v->is_number() ? v->get<double>() : fallback;
}

// The lowest centre of an aggregate touching the substrate: substrate.z_m + R.
double resting_height(const FitConfig& config) {
  return number_at(config.scene_document, "substrate.z_m", 0.0) + number_at(config.scene_document, "particles.radius_m", 0.0);
}

struct Paths {
  std::string aggregate, necks;  // necks "" without a deposition
};

// One generated member in the cache folder: generated (and deposited) unless
// its files are there from an earlier run of the same recipe.
Paths generated_member(const FitConfig& config, std::uint64_t seed, const std::string& folder) {
  const EnsembleSpec& e = config.ensemble;
  const GenerateSpec& g = *e.generate;
  const std::string stem = (fs::path(folder) / ("member_seed" + std::to_string(seed))).string();
  Paths p{stem + ".xyz", e.deposit ? stem + "_necks.csv" : ""};
  if (fs::exists(p.aggregate) && (p.necks.empty() || fs::exists(p.necks))) return p;

  dem::AggregateTarget target{g.n};
  target.fractal_dimension = g.df;
  target.prefactor = g.kf;
  target.radius_m = number_at(config.scene_document, "particles.radius_m", 0.0);
  target.seed = seed;
  dem::GeneratedAggregate made;
  try {
    made = dem::generate_aggregate(target);
  } catch (const std::exception& error) {  // GenerationError, or invalid_argument for a bad radius
    throw InputError(config.path, "key 'ensemble.generate'",
                     "the aggregate of seed " + std::to_string(seed) + " cannot be built: " + error.what());
  }
  if (!e.deposit) {
    io::write_aggregate(p.aggregate, {made.positions_m}, io::AggregateFormat::Xyz, 1.0);
    return p;
  }
  // Deposited with the scene's physics at the start values, as `sootfit deposit -n`.
  const std::string generated = stem + "_generated.xyz";
  io::write_aggregate(generated, {made.positions_m}, io::AggregateFormat::Xyz, 1.0);
  CurveSceneDocument scene{config.scene_document, config.scene_override_keys};
  // Read resting on the substrate (deposit() places it rigidly above anyway).
  scene.document["aggregate"] = aggregate_block(generated, "xyz", 1.0, json::object());
  scene.document["aggregate"]["center_xy"] = true;
  scene.document["aggregate"]["lowest_center_z_m"] = resting_height(config);
  scene.set_keys.push_back("aggregate");
  const afm::Scene s = read_curve_scene(config, scene);
  afm::DepositionOptions options = *e.deposit;
  options.rotation_seed = seed;
  const afm::DepositionResult d = afm::deposit(s, options);
  if (!d.came_to_rest)
    throw InputError(config.path, "key 'ensemble.deposit'",
                     "the aggregate of seed " + std::to_string(seed) + " did not come to rest within max_time_s " +
                         number_text(e.deposit->max_time_s) + " s: raise max_time_s or loosen the rest criterion");
  io::write_aggregate(p.aggregate, {d.positions_m}, io::AggregateFormat::Xyz, 1.0);
  write_neck_list(p.necks, d.intact_necks);
  return p;
}

// The member's scene keys before its probe is known.
EnsembleMember member_of(const FitConfig& config, const std::string& aggregate, const std::string& format,
                         std::optional<double> unit, const std::string& necks, std::optional<std::uint64_t> seed,
                         const std::string& key) {
  EnsembleMember m;
  m.name = fs::path(aggregate).filename().string();
  const json* scene_block = io::find_dotted(config.scene_document, "aggregate");
  m.overrides["aggregate"] = aggregate_block(aggregate, format, unit, scene_block ? *scene_block : json::object());
  if (!necks.empty()) {
    const json* block = io::find_dotted(config.scene_document, "necks");
    if (block && block->is_object()) {
      m.overrides["necks.list"] = read_neck_list(necks, config.path, key + ".necks");
    } else if (key != "ensemble.generate") {  // a deposited member of a scene without necks has none to list
      throw InputError(config.path, "key '" + key + ".necks'",
                       "the scene has no \"necks\" block (spring constants) for the listed necks to use");
    }
  }
  if (seed) m.overrides["seed"] = *seed;
  return m;
}

}  // namespace

void apply_member(json& document, std::vector<std::string>& set_keys, const EnsembleMember& member,
                  const std::string& config_path) {
  for (const auto& [key, value] : member.overrides.items()) {
    if (key == "aggregate") {
      document["aggregate"] = value;
    } else {
      io::set_dotted(document, key, value, config_path);
    }
    set_keys.push_back(key);
  }
  if (member.overrides.contains("necks.list") && document.contains("necks") && document["necks"].is_object()) {
    document["necks"].erase("keep_fraction");  // a listed neck set replaces the random selection
    document["necks"].erase("selection_seed");
  }
}

std::string ensemble_cache_folder(const FitConfig& config) {
  return (fs::path(config.dir) / "ensemble_cache" / recipe_hash(config.ensemble.recipe.dump())).string();
}

int resolve_probe(const ProbeSpec& probe, const std::vector<Eigen::Vector3d>& x, double radius_m, std::uint64_t seed,
                  const std::string& file, const std::string& member) {
  const int n = static_cast<int>(x.size());
  if (probe.kind == ProbeSpec::Kind::Index) {
    if (probe.index >= n)
      throw InputError(file, "key '" + probe.key + "'",
                       "probe particle " + std::to_string(probe.index) + " is outside member " + member + ", which has " +
                           std::to_string(n) + " particles (indices 0 to " + std::to_string(n - 1) + ")");
    return probe.index;
  }
  int top = 0;
  for (int i = 1; i < n; ++i) {
    if (x[static_cast<std::size_t>(i)].z() > x[static_cast<std::size_t>(top)].z()) top = i;
  }
  if (probe.kind == ProbeSpec::Kind::Highest) return top;
  // Within 2R of the top, and reachable from above (no higher particle
  // within 2R in x-y, as the scene reader's "auto" probe), so that the tip
  // starting above it does not start inside another particle.
  const auto covered = [&](int i) {
    for (int j = 0; j < n; ++j) {
      const Eigen::Vector3d& a = x[static_cast<std::size_t>(i)];
      const Eigen::Vector3d& b = x[static_cast<std::size_t>(j)];
      if (j != i && b.z() > a.z() && (b - a).head<2>().norm() < 2.0 * radius_m) return true;
    }
    return false;
  };
  std::vector<int> near_top;
  for (int i = 0; i < n; ++i) {
    if (x[static_cast<std::size_t>(i)].z() >= x[static_cast<std::size_t>(top)].z() - 2.0 * radius_m && !covered(i))
      near_top.push_back(i);
  }
  Random rng(seed);
  return near_top[static_cast<std::size_t>(rng.below(near_top.size()))];
}

std::vector<EnsembleMember> build_ensemble(const FitConfig& config, int threads,
                                           const std::function<void(const std::string&)>& log) {
  const EnsembleSpec& e = config.ensemble;
  std::vector<EnsembleMember> members;
  std::vector<ProbeSpec> probes;
  if (e.generate) {
    const std::string folder = ensemble_cache_folder(config);
    fs::create_directories(folder);
    write_file_atomic((fs::path(folder) / "recipe.json").string(), e.recipe.dump(2) + "\n");
    const std::vector<std::uint64_t>& seeds = e.generate->seeds;
    std::vector<Paths> paths(seeds.size());
    std::mutex log_mutex;
    parallel_for(seeds.size(), threads, [&](std::size_t i) {
      const bool cached = fs::exists((fs::path(folder) / ("member_seed" + std::to_string(seeds[i]) + ".xyz")));
      paths[i] = generated_member(config, seeds[i], folder);
      if (log) {
        std::lock_guard<std::mutex> lock(log_mutex);
        log("ensemble member seed " + std::to_string(seeds[i]) + (cached ? ": reused from " : ": generated into ") + folder);
      }
    });
    for (std::size_t i = 0; i < seeds.size(); ++i) {
      members.push_back(member_of(config, paths[i].aggregate, "xyz", 1.0, paths[i].necks, seeds[i],
                                  "ensemble.generate"));
      members.back().name = "seed " + std::to_string(seeds[i]);
      if (!e.deposit) {  // placed with its lowest sphere on the substrate, not settled
        members.back().overrides["aggregate"]["center_xy"] = true;
        members.back().overrides["aggregate"]["lowest_center_z_m"] = resting_height(config);
      }
      probes.push_back(e.probe);
    }
  } else {
    for (const MemberFileSpec& f : e.files) {
      members.push_back(member_of(config, f.aggregate, f.format, f.length_unit_m, f.necks, f.seed, f.key));
      probes.push_back(f.probe ? *f.probe : e.probe);
    }
  }
  // Every member's scene at the start values: its particles, and its probe.
  const Eigen::VectorXd theta = config.parameters.physical(config.parameters.initial_scaled());
  for (std::size_t i = 0; i < members.size(); ++i) {
    CurveSceneDocument scene = curve_scene_document(config, 0, theta);
    apply_member(scene.document, scene.set_keys, members[i], config.path);
    io::set_dotted(scene.document, "protocol.probe_particle", 0, config.path);
    const afm::Scene s = read_curve_scene(config, scene);
    const std::vector<Eigen::Vector3d> x(s.dem.positions_m.begin(), s.dem.positions_m.end());
    const std::uint64_t seed = e.probe_seed * 1000003ULL + i;
    members[i].probe_particle = resolve_probe(probes[i], x, s.dem.particles.radius_m, seed, config.path, members[i].name);
    members[i].particles = x.size();
    members[i].overrides["protocol.probe_particle"] = members[i].probe_particle;
  }
  return members;
}

}  // namespace sootfit::fit
