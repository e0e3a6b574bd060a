#include "sootfit/io/scene_reader.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sootfit/core/message_text.hpp"
#include "sootfit/core/number_text.hpp"
#include "sootfit/core/resource_limits.hpp"
#include "sootfit/dem/neck_graph.hpp"
#include "sootfit/dem/random.hpp"
#include "sootfit/dem/time_step.hpp"
#include "sootfit/io/aggregate_io.hpp"
#include "sootfit/io/json_object.hpp"
#include "sootfit/io/json_text.hpp"
#include "sootfit/io/scene_blocks.hpp"
#include "scene_checks.hpp"

namespace sootfit::io {

using nlohmann::json;
using dem::Vec3;

SceneOverride SceneOverride::parse(const std::string& assignment) {
  const std::size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw InputError("command line", "'" + truncate_for_message(assignment) + "'", "expected dotted.key=value");
  }
  SceneOverride o{assignment.substr(0, eq), json()};
  const std::string text = assignment.substr(eq + 1);
  try {
    o.value = parse_json_text(text, "command line: --set " + truncate_for_message(o.key));
  } catch (const JsonSyntaxError&) {
    o.value = text;  // not JSON: a string (too deep, or a key twice, is refused)
  }
  return o;
}

void set_dotted(json& document, const std::string& dotted_key, const json& value, const std::string& file) {
  json* node = &document;
  std::stringstream parts(dotted_key);
  std::string part, walked;
  std::vector<std::string> path;
  while (std::getline(parts, part, '.')) path.push_back(part);
  for (std::size_t k = 0; k < path.size(); ++k) {
    if (!node->is_object()) {
      throw InputError(file, "key '" + truncate_for_message(walked) + "'",
                       "cannot set '" + truncate_for_message(dotted_key) + "': not a JSON object");
    }
    walked += (walked.empty() ? "" : ".") + path[k];
    if (k + 1 == path.size()) {
      (*node)[path[k]] = value;
    } else {
      node = &(*node)[path[k]];
      if (node->is_null()) *node = json::object();
    }
  }
}

const json* find_dotted(const json& document, const std::string& dotted_key) {
  const json* node = &document;
  std::stringstream parts(dotted_key);
  std::string part;
  while (std::getline(parts, part, '.')) {
    if (!node->is_object() || !node->contains(part)) return nullptr;
    node = &node->at(part);
  }
  return node;
}

afm::Scene read_scene(const std::string& path, const std::vector<SceneOverride>& overrides) {
  std::shared_ptr<JsonSource> source;
  json document = parse_json_file(path, source);
  std::vector<std::string> set_keys;
  for (const SceneOverride& o : overrides) {
    set_dotted(document, o.key, o.value, path);
    set_keys.push_back(o.key);
  }
  return read_scene_json(document, path, source->text, set_keys);
}

namespace {

const nlohmann::json kEmptyObject = nlohmann::json::object();

// Reads the aggregate and places it; checks overlaps.
AggregateGeometry read_positions(const JsonObject& a, const std::string& scene_path, double radius,
                                 std::vector<std::string>& warnings) {
  const std::string file = a.string("file");
  const std::filesystem::path resolved = std::filesystem::path(scene_path).parent_path() / file;
  const AggregateFormat format = a.has("format")
                                     ? aggregate_format_from_string(a.string("format", {"mackowski", "vtk", "xyz"}),
                                                                    a.file(), "key '" + a.key_path("format") + "'")
                                     : format_from_extension(resolved.string());
  const double unit = format == AggregateFormat::Xyz ? a.number("length_unit_m", Range::positive())
                                                     : a.number_or("length_unit_m", radius, Range::positive());
  AggregateGeometry geometry;
  try {
    geometry = read_aggregate(resolved.string(), format, unit);
  } catch (const InputError& e) {
    throw a.error("file", std::string("cannot use the aggregate: ") + e.what());
  }
  if (geometry.sphere_radius_m && std::abs(*geometry.sphere_radius_m - radius) > 1e-6 * radius) {
    throw a.error("file", "the spheres of " + resolved.string() + " have the radius " +
                              number_text(*geometry.sphere_radius_m) + " m (its first column x length_unit_m " +
                              number_text(unit) + " m), but particles.radius_m is " + number_text(radius) +
                              " m: expected the same radius (check length_unit_m)");
  }
  std::vector<Vec3>& x = geometry.positions_m;
  if (a.boolean_or("center_xy", false)) {
    Vec3 mean = Vec3::Zero();
    for (const Vec3& p : x) mean += p;
    mean /= static_cast<double>(x.size());
    for (Vec3& p : x) p.head<2>() -= mean.head<2>();
  }
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(x[i].cwiseAbs().maxCoeff() <= 1.0)) {
      throw a.error("file", "particle " + std::to_string(i) + " of " + resolved.string() +
                                " lies more than 1 m from the origin: check length_unit_m");
    }
  }
  if (const auto lowest = a.optional_number("lowest_center_z_m", Range{-1.0, 1.0})) {
    double z_min = x.front().z();
    for (const Vec3& p : x) z_min = std::min(z_min, p.z());
    for (Vec3& p : x) p.z() += *lowest - z_min;
  }
  // Overlap depth relative to the diameter.
  const double max_overlap = a.number_or("max_overlap_fraction", 0.1, Range::fraction());
  double worst = 0.0;
  dem::PairIndex worst_pair{0, 0};
  for (const dem::PairIndex& p : dem::pairs_within(x, 2.0 * radius)) {
    const double overlap = 1.0 - (x[p.first] - x[p.second]).norm() / (2.0 * radius);
    if (overlap > worst) {
      worst = overlap;
      worst_pair = p;
    }
  }
  std::ostringstream what;
  what << "particles " << worst_pair.first << " and " << worst_pair.second << " of " << resolved.string()
       << " overlap by " << 100.0 * worst << " % of the diameter";
  if (worst > max_overlap) {
    throw a.error("file", what.str() + "; at most " + number_text(100.0 * max_overlap, 3) +
                              " % is allowed (aggregate.max_overlap_fraction)");
  }
  if (worst > 0.005) warnings.push_back(what.str());
  return geometry;
}

// The positions a scene may place things at: within 1 m of the origin, like
// the particles (read_positions), so that every distance stays finite.
const Range kPositionRange{-1.0, 1.0};

// Particles that no other particle covers from above, the candidates for the probe.
std::vector<int> uncovered_particles(const std::vector<Vec3>& x, double radius) {
  std::vector<int> out;
  for (std::size_t i = 0; i < x.size(); ++i) {
    bool covered = false;
    for (std::size_t j = 0; j < x.size() && !covered; ++j) {
      covered = j != i && x[j].z() > x[i].z() && (x[j] - x[i]).head<2>().norm() < 2.0 * radius;
    }
    if (!covered) out.push_back(static_cast<int>(i));
  }
  return out;
}

afm::LinearProfile read_linear_profile(const JsonObject& p, double z0, double probe_top) {
  afm::LinearProfile lp;
  lp.approach_speed_m_s = p.number("approach_speed_m_s", Range::positive());
  if (p.has("turnaround_s") && p.has("indentation_m")) {
    throw p.error("turnaround_s", "give either turnaround_s or indentation_m, not both");
  }
  if (p.has("turnaround_s")) {
    lp.turnaround_z_m = z0 - lp.approach_speed_m_s * p.number("turnaround_s", Range::non_negative());
  } else {
    lp.turnaround_z_m = probe_top - p.number("indentation_m", kPositionRange);
    if (lp.turnaround_z_m > z0) throw p.error("indentation_m", "the turnaround lies above the start height");
  }
  lp.dwell_s = p.number_or("dwell_s", 0.0, Range::non_negative());
  lp.retract_speed_m_s = p.number_or("retract_speed_m_s", lp.approach_speed_m_s, Range::positive());
  lp.final_z_m = p.number_or("final_height_m", z0, kPositionRange);
  if (lp.final_z_m < lp.turnaround_z_m) throw p.error("final_height_m", "must lie above the turnaround height");
  return lp;
}

// The quasi-static path (afm/quasi_static.hpp); a speed or any other key of
// the dynamic profiles is an unknown key here.
afm::QuasiStaticPath read_quasi_static_path(const JsonObject& p, double z0, double probe_top) {
  afm::QuasiStaticPath q;
  q.start_z_m = z0;
  if (p.has("indentation_m") == p.has("trigger_force_N")) {
    throw p.error("indentation_m", "give exactly one of indentation_m and trigger_force_N (where the approach turns)");
  }
  if (p.has("indentation_m")) {
    q.turnaround_z_m = probe_top - p.number("indentation_m", kPositionRange);
    if (*q.turnaround_z_m > z0) throw p.error("indentation_m", "the turnaround lies above the start height");
  } else {
    q.trigger_force_N = p.number("trigger_force_N", Range::positive());
  }
  // Only a trigger needs a limit; with an indentation the key stays unknown.
  if (q.trigger_force_N) q.approach_limit_z_m = probe_top - p.number_or("approach_limit_m", 1e-5, Range::positive());
  q.dwell_s = p.number_or("dwell_s", 0.0, Range{0.0, 1e-6, false, false});
  const double turn = q.turnaround_z_m ? *q.turnaround_z_m : q.approach_limit_z_m;
  q.final_z_m = p.number_or("final_height_m", z0, kPositionRange);
  if (q.final_z_m < turn) throw p.error("final_height_m", "must lie above the turnaround height");
  q.step_m = p.number("step_m", Range{0.0, 1e-6, true, false});
  q.min_step_m = p.number_or("min_step_m", q.step_m / 16.0, Range::positive());
  if (q.min_step_m > q.step_m) throw p.error("min_step_m", "must be at most step_m (" + number_text(q.step_m) + " m)");
  q.max_step_m = p.number_or("max_step_m", 8.0 * q.step_m, Range{0.0, 1e-6, true, false});
  if (q.max_step_m < q.step_m) throw p.error("max_step_m", "must be at least step_m (" + number_text(q.step_m) + " m)");
  q.force_tolerance_N = p.number("force_tolerance_N", Range::positive());
  q.max_relax_steps = static_cast<std::uint64_t>(p.integer_or("max_relax_steps", 200000, 1, 1000000000));
  q.snap_dynamics_s = p.number_or("snap_dynamics_s", 5e-9, Range{0.0, 1e-6, false, false});
  q.mass_scaling = p.boolean_or("mass_scaling", true);
  q.active_set = p.boolean_or("active_set", false);
  const double travel = (z0 - turn) + (q.final_z_m - turn);
  if (travel / q.min_step_m > 1e9) {
    throw p.error("min_step_m", "the path of " + number_text(travel) + " m would take more than 1e9 steps of min_step_m");
  }
  return q;
}

// A quasi-static run starts from a tip that touches nothing.
void check_tip_outside(const afm::Scene& scene, const JsonObject& protocol) {
  const auto& x = scene.dem.positions_m;
  const double R = scene.dem.particles.radius_m;
  const Vec3& probe = x[scene.probe_particle];
  const Vec3 apex(probe.x() + scene.tip_offset_x_m, probe.y() + scene.tip_offset_y_m, scene.quasi_static->start_z_m);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double gap = afm::closest_surface_point(scene.tip->geometry, apex, x[i]).distance - R;
    if (afm::inside_tip(scene.tip->geometry, apex, x[i])) {
      throw protocol.error("start_gap_m", "the tip starts inside the aggregate: particle " + std::to_string(i) +
                                              " lies inside the tip; expected a start height above every particle");
    }
    if (gap < 0.0) {
      throw protocol.error("start_gap_m", "the tip starts inside the aggregate: particle " + std::to_string(i) +
                                              " overlaps it by " + number_text(-gap) +
                                              " m; expected a start height above every particle");
    }
  }
}

void read_tip_and_protocol(const JsonObject& root, afm::Scene& scene, const std::optional<JsonObject>& hamaker) {
  const double R = scene.dem.particles.radius_m;
  const JsonObject tip = root.object("tip");
  afm::TipParams params;
  const std::string shape = tip.string("shape", {"sphere", "pyramid"});
  params.geometry = shape == "sphere" ? afm::TipGeometry::sphere(tip.number("radius_m", Range::positive()))
                                      : afm::TipGeometry::published_pyramid(tip.number_or("scale_m", R, Range::positive()));
  if (const auto c = tip.optional_object("contact")) params.contact = read_contact(*c, true);
  if (hamaker && hamaker->has("tip")) params.hamaker = read_hamaker(*hamaker, "tip");
  tip.finish();

  const JsonObject p = root.object("protocol");
  const auto& x = scene.dem.positions_m;
  if (p.has("probe_particle") && p.value("probe_particle").is_number()) {
    scene.probe_particle = static_cast<int>(p.integer("probe_particle", 0, static_cast<std::int64_t>(x.size()) - 1));
  } else {
    p.string_or("probe_particle", "auto", {"auto"});
    const std::vector<int> candidates = uncovered_particles(x, R);
    Random rng(scene.seed);
    scene.probe_particle = candidates[rng.below(candidates.size())];
  }
  const Vec3& probe = x[scene.probe_particle];
  scene.tip_offset_x_m = p.number_or("offset_x_m", 0.0, Range{-1e-3, 1e-3, false, false});
  scene.tip_offset_y_m = p.number_or("offset_y_m", 0.0, Range{-1e-3, 1e-3, false, false});
  const double probe_top = probe.z() + R;
  const double z0 = probe_top + p.number_or("start_gap_m", 2e-9, kPositionRange);
  const std::string profile = p.string("profile", {"linear", "smooth_reversal", "quasi_static"});
  if (profile == "linear") {
    scene.protocol.emplace(z0, read_linear_profile(p, z0, probe_top));
  } else if (profile == "smooth_reversal") {
    afm::SmoothReversalProfile sp;
    sp.speed_m_s = p.number("speed_m_s", Range::positive());
    sp.t_rev_s = p.number("t_rev_s", Range::non_negative());
    sp.sharpness_1_s = p.number_or("sharpness_1_s", 1e8, Range::positive());
    sp.duration_s = p.number("duration_s", Range::positive());
    scene.protocol.emplace(z0, sp);
  } else {
    scene.quasi_static = read_quasi_static_path(p, z0, probe_top);
    scene.protocol = afm::Protocol::held_at(z0);
  }
  p.finish();
  scene.tip = params;
  if (scene.quasi_static) check_tip_outside(scene, p);
}

void read_cantilever(const JsonObject& c, afm::Scene& scene) {
  const std::string mode = c.string("mode", {"filter", "coupled", "none"});
  auto& spec = scene.cantilever;
  spec.mode = mode == "filter" ? afm::CantileverMode::Filter
                               : mode == "coupled" ? afm::CantileverMode::Coupled : afm::CantileverMode::None;
  if (scene.quasi_static && spec.mode == afm::CantileverMode::Filter) {
    throw c.error("mode", "the quasi-static protocol has no time axis to filter: use \"coupled\" (with k_c_N_m) or \"none\"");
  }
  // Quasi-statically the cantilever is a spring: its frequency is not needed.
  const bool dynamics = spec.mode != afm::CantileverMode::None &&
                        !(scene.quasi_static && !c.has("f0_Hz") && !c.has("omega0_rad_s"));
  if (dynamics) {
    if (c.has("f0_Hz") == c.has("omega0_rad_s")) throw c.error("f0_Hz", "give exactly one of f0_Hz and omega0_rad_s");
    const double w0 = c.has("f0_Hz") ? 2.0 * std::numbers::pi * c.number("f0_Hz", Range::positive())
                                     : c.number("omega0_rad_s", Range::positive());
    double zeta = c.number_or("damping_ratio", 1.0, Range::non_negative());
    if (c.has("quality_factor")) zeta = 0.5 / c.number("quality_factor", Range::positive());
    spec.params = afm::CantileverParams{w0, zeta};
    spec.filter_every_steps = static_cast<int>(c.integer_or("filter_every_steps", 1, 1, 1000000));
  }
  if (spec.mode == afm::CantileverMode::Coupled) spec.k_c_N_m = c.number("k_c_N_m", Range::positive());
  c.finish();
}

}  // namespace

afm::Scene read_scene_json(const json& document, const std::string& path, const std::string& text,
                           const std::vector<std::string>& set_elsewhere, const std::string& set_by) {
  auto source = std::make_shared<const JsonSource>(JsonSource{path, text, set_elsewhere, set_by});
  const JsonObject root(document, source, "");
  afm::Scene scene;
  scene.path = path;
  scene.description = root.string_or("description", "");
  scene.seed = static_cast<std::uint64_t>(root.integer_or("seed", 1, 0, INT64_MAX));

  const JsonObject particles = root.object("particles");
  // Lengths are bounded far beyond any aggregate, so that sums stay finite.
  scene.dem.particles.radius_m = particles.number("radius_m", Range{0.0, 1e-3, true, false});
  scene.dem.particles.density_kg_m3 = particles.number("density_kg_m3", Range::positive());
  particles.finish();
  const double R = scene.dem.particles.radius_m;

  const JsonObject aggregate = root.object("aggregate");
  AggregateGeometry geometry = read_positions(aggregate, path, R, scene.warnings);
  aggregate.finish();
  scene.dem.positions_m = std::move(geometry.positions_m);
  scene.dem.velocities_m_s = std::move(geometry.velocities_m_s);
  scene.dem.angular_velocities_rad_s = std::move(geometry.angular_velocities_rad_s);
  const std::size_t n = scene.dem.positions_m.size();
  if (root.has("initial_velocity_m_s")) {
    if (!scene.dem.velocities_m_s.empty()) {
      throw root.error("initial_velocity_m_s", "the aggregate file gives each particle its velocity (columns "
                                               "vx_m_s,vy_m_s,vz_m_s): give one or the other");
    }
    scene.dem.velocities_m_s.assign(n, read_vector(root, "initial_velocity_m_s"));
  }

  if (const auto c = root.optional_object("contact")) scene.dem.contact = read_contact(*c, true);
  const std::optional<JsonObject> hamaker = root.optional_object("hamaker");
  if (hamaker) {
    if (hamaker->has("particle")) scene.dem.hamaker = read_hamaker(*hamaker, "particle");
  }
  if (const auto necks = root.optional_object("necks")) {
    scene.dem.necks = read_necks(*necks, scene.dem.positions_m, R, scene.seed, scene.neck_summary, scene.warnings);
  }
  if (const auto s = root.optional_object("substrate")) {
    dem::SubstrateParams sub;
    sub.z_m = s->number_or("z_m", 0.0, kPositionRange);
    if (const auto c = s->optional_object("contact")) sub.contact = read_contact(*c, true);
    if (hamaker && hamaker->has("substrate")) sub.hamaker = read_hamaker(*hamaker, "substrate");
    s->finish();
    scene.dem.substrate = sub;
    check_above_substrate(scene.dem.positions_m, R, sub.z_m, aggregate, *s, scene.warnings);
  }
  if (const auto a = root.optional_object("air_drag")) {
    dem::AirDragParams air;
    air.viscosity_Pa_s = a->number_or("viscosity_Pa_s", air.viscosity_Pa_s, Range{0.0, 1.0, true, false});
    air.mean_free_path_m = a->number_or("mean_free_path_m", air.mean_free_path_m, Range{0.0, 1e-3, false, false});
    a->finish();
    scene.dem.air_drag = air;
  }
  if (root.has("tip") || root.has("protocol")) read_tip_and_protocol(root, scene, hamaker);
  if (hamaker) {
    if (!scene.tip && hamaker->has("tip")) throw hamaker->error("tip", "a tip Hamaker constant needs a \"tip\" block");
    if (!scene.dem.substrate && hamaker->has("substrate")) {
      throw hamaker->error("substrate", "a substrate Hamaker constant needs a \"substrate\" block");
    }
    hamaker->finish();
  }
  if (const auto c = root.optional_object("cantilever")) read_cantilever(*c, scene);
  if (scene.cantilever.mode != afm::CantileverMode::None && !scene.tip) {
    throw root.error("cantilever", "a cantilever needs a \"tip\" and a \"protocol\"");
  }
  if (scene.tip && scene.tip->contact) {
    const bool coupled = scene.cantilever.mode == afm::CantileverMode::Coupled;
    const double w0 = scene.cantilever.params.omega0_rad_s;
    // The quasi-static relaxation gives the tip the mass of one particle (afm/experiment.cpp).
    const double tip_mass = !coupled ? 0.0 : scene.quasi_static ? scene.dem.particles.mass_kg() : scene.cantilever.k_c_N_m / (w0 * w0);
    scene.dem.other_surfaces.push_back({"tip", *scene.tip->contact, tip_mass});
  }

  const JsonObject time = root.has("time") || !scene.quasi_static ? root.object("time") : JsonObject(kEmptyObject, source, "time");
  if (time.has("dt_s") && time.value("dt_s").is_string()) {
    time.string("dt_s", {"auto"});
  } else if (time.has("dt_s")) {
    scene.dem.dt_s = time.number("dt_s", Range::positive());
  }
  scene.dem.skin_m = time.number_or("pair_skin_m", 0.0, Range::non_negative());
  check_time_step_estimate(dem::estimate_time_step(scene.dem), scene.dem.particles.mass_kg(), root);
  const double dt = dem::time_step_of(scene.dem);
  if (!scene.quasi_static && time.has("steps") && time.has("duration_s")) {
    throw time.error("steps", "give either steps or duration_s, not both");
  }
  if (scene.quasi_static) {
    // The path sets the run: steps and duration_s stay unknown keys here.
  } else if (time.has("steps")) {
    scene.steps = static_cast<std::uint64_t>(time.integer("steps", 0, INT64_MAX));
  } else {
    const double duration = scene.protocol ? time.number_or("duration_s", scene.protocol->duration_s(), Range::positive())
                                           : time.number("duration_s", Range::positive());
    const double steps = std::ceil(duration / dt);
    if (!(steps >= 0.0 && steps <= 1e15)) {
      throw time.error("duration_s", "the run would need " + (std::isfinite(steps) ? number_text(steps) : std::string("more than 1e308")) + " steps of " + number_text(dt) + " s" +
                                         (scene.dem.dt_s > 0.0 ? std::string() : " (the automatic time step)") +
                                         "; at most 1e15 are accepted");
    }
    scene.steps = static_cast<std::uint64_t>(steps);
  }
  time.finish();

  if (const auto o = root.optional_object("output")) {
    scene.output.sample_every_steps = static_cast<std::uint64_t>(o->integer_or("sample_every_steps", 100, 1, INT64_MAX));
    scene.output.trajectory_every_steps = static_cast<std::uint64_t>(o->integer_or("trajectory_every_steps", 0, 0, INT64_MAX));
    o->finish();
  }
  root.finish();

  // Absurd runs are refused here, before the simulation and its curve are allocated.
  const double count = static_cast<double>(n), steps = static_cast<double>(scene.steps);
  if (const auto problem = limits::run_time_problem(count, steps)) {
    throw time.has("steps") || time.has("duration_s") ? time.error(time.has("steps") ? "steps" : "duration_s", *problem)
                                                      : root.error("protocol", *problem);
  }
  const double curve_rows = scene.tip ? steps / static_cast<double>(scene.output.sample_every_steps) + 2.0 : 0.0;
  if (const auto problem = limits::run_memory_problem(count, curve_rows)) {
    throw curve_rows * limits::kCurveSampleBytes > count * limits::kSimulationBytesPerParticle
        ? root.error("output.sample_every_steps", *problem)
        : aggregate.error("file", *problem);
  }
  return scene;
}

}  // namespace sootfit::io
