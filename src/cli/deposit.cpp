// sootfit deposit SCENE [--aggregate FILE | -n N ...] [--rotation-seed S |
// --rotation ax,ay,az] -o OUT [--necks-out NECKS.csv]: drops an aggregate onto
// the substrate with the scene's physics until it rests (afm/deposition.hpp),
// and writes the deposited aggregate, its intact necks and a summary.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "checks.hpp"
#include "commands.hpp"
#include "sootfit/afm/deposition.hpp"
#include "sootfit/core/atomic_file.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/core/message_text.hpp"
#include "sootfit/core/resource_limits.hpp"
#include "sootfit/dem/aggregate_generator.hpp"
#include "sootfit/dem/time_step.hpp"
#include "sootfit/io/aggregate_io.hpp"
#include "sootfit/io/scene_reader.hpp"

namespace sootfit::cli {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct DepositCliOptions {
  std::string scene;
  std::vector<std::string> sets;
  std::optional<std::string> aggregate;
  std::optional<double> length_unit_m;
  std::optional<int> n;
  double df = 1.8;
  double kf = 1.3;
  std::uint64_t seed = 1;
  std::optional<std::uint64_t> rotation_seed;
  std::optional<std::string> rotation;
  // The deposition's own options (speed, start gap, rest criteria, time
  // limit), with their defaults: the command line sets them directly.
  afm::DepositionOptions deposition;
  std::string out;
  std::optional<std::string> necks_out;
  bool quiet = false;
  // Which of the generator options were given (they need -n).
  CLI::Option* df_option = nullptr;
  CLI::Option* kf_option = nullptr;
  CLI::Option* seed_option = nullptr;
};

// The scene's particle radius, needed before the scene is read (to generate
// an aggregate, or to give a file's unit). A scene whose radius cannot be
// found this way is read normally, so that the reader reports what is wrong.
double scene_radius(const std::string& path, const std::vector<io::SceneOverride>& overrides) {
  try {
    std::shared_ptr<io::JsonSource> source;
    json document = io::parse_json_file(path, source);
    for (const io::SceneOverride& o : overrides) io::set_dotted(document, o.key, o.value, path);
    const json* r = io::find_dotted(document, "particles.radius_m");
    if (r && r->is_number() && r->get<double>() > 0.0 && std::isfinite(r->get<double>())) return r->get<double>();
  } catch (const std::exception&) {
  }
  io::read_scene(path, overrides);  // throws the reader's own error
  throw InputError(path, "particles.radius_m", "expected a positive particle radius");
}

dem::Vec3 parse_rotation(const std::string& text) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string part;
  while (std::getline(in, part, ',')) {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    while (used < part.size() && std::isspace(static_cast<unsigned char>(part[used]))) ++used;
    if (part.empty() || used != part.size() || !std::isfinite(v)) {
      throw InputError(kCommandLine, "--rotation", "expected three numbers ax,ay,az (a rotation vector in rad), got '" + truncate_for_message(text) + "'");
    }
    values.push_back(v);
  }
  if (values.size() != 3) {
    throw InputError(kCommandLine, "--rotation", "expected three numbers ax,ay,az (a rotation vector in rad), got '" + truncate_for_message(text) + "'");
  }
  return {values[0], values[1], values[2]};
}

dem::AggregateTarget generator_target(const DepositCliOptions& o, double radius_m) {
  dem::AggregateTarget target{o.n.value_or(0)};
  target.fractal_dimension = o.df;
  target.prefactor = o.kf;
  target.radius_m = radius_m;
  target.seed = o.seed;
  return target;
}

void check(const DepositCliOptions& o) {
  if (o.aggregate && o.n) throw InputError(kCommandLine, "--aggregate", "give either --aggregate or -n, not both");
  if (!o.n && (o.df_option->count() || o.kf_option->count() || o.seed_option->count()))
    throw InputError(kCommandLine, "--df/--kf/--seed", "these choose a generated aggregate and need -n");
  if (o.length_unit_m && !o.aggregate) throw InputError(kCommandLine, "--length-unit-m", "only applies to --aggregate");
  if (o.length_unit_m && (!(*o.length_unit_m > 0.0) || !std::isfinite(*o.length_unit_m)))
    throw InputError(kCommandLine, "--length-unit-m", "expected a positive, finite length in metres");
  if (o.n) check_fractal_target(generator_target(o, 14e-9), "");
  if (o.rotation && o.rotation_seed)
    throw InputError(kCommandLine, "--rotation", "give either --rotation or --rotation-seed, not both");
  afm::check_deposition_options(o.deposition, {kCommandLine,
                                                {{"speed_m_s", "--speed"},
                                                 {"start_gap_R", "--start-gap"},
                                                 {"ke_per_particle_J", "--ke-per-particle-J"},
                                                 {"rest_steps", "--rest-steps"},
                                                 {"rest_displacement_m", "--rest-displacement-m"},
                                                 {"max_time_s", "--max-time-s"},
                                                 {"rotation_vector_rad", "--rotation"}}});
  io::format_from_extension(o.out);  // a known extension before any folder is made
  const std::string summary = summary_path_for(o.out).string();
  check_output_file("-o", o.out);
  check_output_file("-o", summary);
  if (o.necks_out) check_output_file("--necks-out", *o.necks_out);
  std::vector<NamedFile> files = {{"-o", o.out}, {"-o (its summary)", summary}};
  if (o.necks_out) files.push_back({"--necks-out", *o.necks_out});
  if (o.aggregate) {
    files.insert(files.begin(), {"--aggregate", *o.aggregate});
    // The summary `sootfit aggregate` wrote beside it, kept too.
    const std::string input_summary = summary_path_for(*o.aggregate).string();
    if (fs::exists(input_summary)) files.insert(files.begin() + 1, {"--aggregate (its summary)", input_summary});
  }
  check_distinct_files(files);
}

// The time limit allows a run of so many steps: refused, naming
// --max-time-s, beyond the accepted run time (resource_limits.hpp).
void check_run_length(const DepositCliOptions& o, std::size_t particles, double dt_s) {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) return;  // the simulation reports a scene without a step
  const double steps = std::ceil(o.deposition.max_time_s / dt_s);
  if (const auto problem = limits::run_time_problem(static_cast<double>(particles), steps))
    throw InputError(kCommandLine, "--max-time-s",
                     "at most " + number_text(o.deposition.max_time_s) + " s in steps of " + number_text(dt_s) + " s: " + *problem);
}

// Without gravity only the substrate's Hamaker attraction brings down an
// aggregate that starts at rest: refused, naming --speed, when the start gap
// is beyond its reach.
void check_it_can_land(const DepositCliOptions& o, const afm::Scene& scene) {
  if (o.deposition.speed_m_s > 0.0) return;
  const double gap_m = o.deposition.start_gap_R * scene.dem.particles.radius_m;
  const auto& hamaker = scene.dem.substrate->hamaker;
  if (hamaker && gap_m < hamaker->cutoff_gap_m) return;
  const std::string reach = hamaker ? "beyond the reach of the substrate's Hamaker attraction (cut-off gap " +
                                          number_text(hamaker->cutoff_gap_m) + " m)"
                                    : "and the substrate has no Hamaker attraction";
  throw InputError(kCommandLine, "--speed",
                   "with --speed 0 the aggregate starts at rest " + number_text(gap_m) + " m above the substrate, " +
                       reach + ", and nothing else pulls it down (the model has no gravity): give a downward speed" +
                       (hamaker ? " or a smaller --start-gap" : ""));
}

// N particles are one aggregate when N - 1 necks join them (the necks form a
// spanning forest); fewer necks leave pieces that deposit on their own.
void warn_if_in_pieces(const DepositCliOptions& o, const afm::Scene& scene) {
  const std::size_t n = scene.dem.positions_m.size();
  const std::size_t necks = static_cast<std::size_t>(scene.neck_summary.kept);
  if (n < 2 || necks + 1 >= n) return;
  std::cerr << "warning: deposit: the necks of " << o.scene << " hold the " << n << " particles in " << n - necks
            << " separate pieces (" << n - 1 << (n == 2 ? " neck" : " necks") << " would join them all): the pieces fall and land on their own\n";
}

// A rest window longer than the time limit means the run can only end at
// the limit (fine for a short look, not for a deposition): say so up front.
void warn_if_rest_window_exceeds_limit(const DepositCliOptions& o, double dt_s) {
  if (static_cast<double>(o.deposition.rest_steps) * dt_s > o.deposition.max_time_s)
    std::cerr << "warning: deposit: --rest-steps " << o.deposition.rest_steps << " steps of " << number_text(dt_s)
              << " s last longer than --max-time-s " << number_text(o.deposition.max_time_s)
              << " s: the run will end at the time limit, not at rest\n";
}

// Removes a temporary file when it goes out of scope.
struct TemporaryFile {
  fs::path path;
  ~TemporaryFile() {
    std::error_code ignored;
    if (!path.empty()) fs::remove(path, ignored);
  }
};

json pairs_json(const std::vector<double>& v) { return json(v); }

int run_deposit(const DepositCliOptions& o) {
  check(o);
  const dem::Vec3 rotation_vector = o.rotation ? parse_rotation(*o.rotation) : dem::Vec3::Zero();
  const io::AggregateFormat out_format = io::format_from_extension(o.out);

  std::vector<io::SceneOverride> overrides;
  for (const std::string& s : o.sets) overrides.push_back(io::SceneOverride::parse(s));

  json source = {{"from", "scene"}};
  TemporaryFile temporary;
  if (o.aggregate) {
    const io::AggregateFormat format = io::format_from_extension(*o.aggregate);
    const double unit = o.length_unit_m ? *o.length_unit_m : scene_radius(o.scene, overrides);
    io::read_aggregate(*o.aggregate, format, unit);  // a bad file is reported by its own name and line
    overrides.push_back({"aggregate.file", fs::absolute(*o.aggregate).string()});
    overrides.push_back({"aggregate.format", io::to_string(format)});
    overrides.push_back({"aggregate.length_unit_m", unit});
    source = {{"from", "file"}, {"file", *o.aggregate}, {"format", io::to_string(format)}, {"length_unit_m", unit}};
  } else if (o.n) {
    const double R = scene_radius(o.scene, overrides);
    const dem::GeneratedAggregate generated = generate_or_explain(generator_target(o, R));
    // In metres (unit 1, which reads back bitwise), so that the scene reader
    // sees exactly the generated centres and builds their necks.
    static int counter = 0;
    temporary.path = fs::temp_directory_path() /
                     ("sootfit_deposit_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".xyz");
    io::write_aggregate(temporary.path.string(), {generated.positions_m}, io::AggregateFormat::Xyz, 1.0);
    overrides.push_back({"aggregate.file", temporary.path.string()});
    overrides.push_back({"aggregate.format", "xyz"});
    overrides.push_back({"aggregate.length_unit_m", 1.0});
    source = {{"from", "generated"}, {"n", *o.n}, {"df", o.df}, {"kf", o.kf}, {"seed", o.seed},
              {"measured_df", generated.fitted_df}, {"measured_kf", generated.fitted_kf}, {"rg_m", generated.rg_m}};
  }
  const afm::Scene scene = io::read_scene(o.scene, overrides);
  const double dt_s = dem::time_step_of(scene.dem);
  check_run_length(o, scene.dem.positions_m.size(), dt_s);
  warn_if_rest_window_exceeds_limit(o, dt_s);
  for (const std::string& w : scene.warnings) std::cerr << "warning: " << o.scene << ": " << w << "\n";
  if (!scene.dem.substrate) {
    throw InputError(o.scene, "substrate", "deposition needs a substrate to land on: the scene has no \"substrate\" block");
  }
  check_it_can_land(o, scene);
  warn_if_in_pieces(o, scene);

  afm::DepositionOptions options = o.deposition;
  if (o.rotation) options.rotation_vector_rad = rotation_vector;
  options.rotation_seed = o.rotation_seed.value_or(1);
  if (!o.quiet) {
    options.progress = [](const afm::DepositionProgress& p) {
      // The run may stop at rest long before the time limit: the ETA is the
      // latest it can end.
      const double limit_eta_s =
          p.step > 0 ? p.wall_s * static_cast<double>(p.max_steps - p.step) / static_cast<double>(p.step) : 0.0;
      std::fprintf(stderr,
                   "deposit: step %llu (limit %llu), t = %.4g s, kinetic energy per particle %.3g J, "
                   "%llu quiet steps, %.1f s elapsed, time limit reached in at most %.0f s (ETA)\n",
                   static_cast<unsigned long long>(p.step), static_cast<unsigned long long>(p.max_steps), p.time_s,
                   p.ke_per_particle_J, static_cast<unsigned long long>(p.quiet_steps), p.wall_s, limit_eta_s);
    };
  }
  options.stop = &stop_requested();
  const afm::DepositionResult result = afm::deposit(scene, options);

  // The deposited aggregate, in units of R; what the summary reports is what
  // the file gives back when it is read.
  const double R = scene.dem.particles.radius_m;
  create_folder_of(o.out);
  io::write_aggregate(o.out, {result.positions_m}, out_format, R);
  const std::vector<dem::Vec3> written = io::read_aggregate(o.out, out_format, R).positions_m;
  const afm::RestingStats rest = afm::resting_stats(written, R, result.substrate_z_m, options.touching_gap_m);

  if (o.necks_out) {
    create_folder_of(*o.necks_out);
    write_file_atomic(*o.necks_out, [&](std::ostream& out) {
      out << "particle_i,particle_j\n";
      for (const dem::PairIndex& p : result.intact_necks) out << p.first << ',' << p.second << '\n';
    });
  }

  const Eigen::Quaterniond& q = result.rotation;
  json rotation = o.rotation ? json{{"vector_rad", pairs_json({rotation_vector.x(), rotation_vector.y(), rotation_vector.z()})}}
                             : json{{"seed", options.rotation_seed}};
  rotation["quaternion_wxyz"] = pairs_json({q.w(), q.x(), q.y(), q.z()});
  json summary = {
      {"scene", o.scene},
      {"aggregate", source},
      {"particles", written.size()},
      {"radius_m", R},
      {"rotation", rotation},
      {"speed_m_s", o.deposition.speed_m_s},
      {"start_gap_m", result.start_gap_m},
      {"substrate_z_m", result.substrate_z_m},
      {"lowest_center_z_m", rest.lowest_center_z_m},
      {"highest_center_z_m", rest.highest_center_z_m},
      {"height_m", rest.highest_center_z_m + R - result.substrate_z_m},
      {"touching_substrate", rest.touching},
      {"touching_gap_m", options.touching_gap_m},
      {"necks_initial", result.initial_necks.size()},
      {"necks_intact", result.intact_necks.size()},
      {"came_to_rest", result.came_to_rest},
      {"rest_criterion",
       {{"ke_per_particle_J", o.deposition.ke_per_particle_J}, {"steps", o.deposition.rest_steps}, {"displacement_m", o.deposition.rest_displacement_m}}},
      {"final_ke_per_particle_J", result.final_ke_per_particle_J},
      {"simulated_time_s", result.time_s},
      {"max_time_s", o.deposition.max_time_s},
      {"steps", result.steps},
      {"dt_s", result.dt_s},
      {"wall_seconds", result.wall_s},
      {"interrupted", result.interrupted},
      {"output", o.out},
      {"output_format", io::to_string(out_format)},
      {"output_length_unit_m", R},
      {"necks_out", o.necks_out ? json(*o.necks_out) : json(nullptr)},
  };
  write_file_atomic(summary_path_for(o.out).string(), summary.dump(2) + "\n");
  std::cout << summary.dump(2) << "\n";
  std::cout << "deposited " << written.size() << " particles: " << (result.came_to_rest ? "at rest" : "NOT at rest")
            << " after " << result.steps << " steps (" << result.time_s << " s), " << rest.touching
            << " touching the substrate; written to " << o.out << ", summary " << summary_path_for(o.out).string() << "\n";
  if (result.interrupted) {
    std::cerr << "deposit: interrupted at step " << result.steps << "; the outputs hold the state reached\n";
    return 130;
  }
  if (!result.came_to_rest) {
    std::string why;
    if (rest.touching == 0) {
      why = "no particle touches the substrate at the end (it bounced off, or has not landed yet)";
    } else if (result.final_ke_per_particle_J > o.deposition.ke_per_particle_J) {
      why = "kinetic energy per particle " + number_text(result.final_ke_per_particle_J) +
            " J at the end, above the threshold " + number_text(o.deposition.ke_per_particle_J) + " J";
    } else {
      why = "the kinetic energy is below the threshold at the end, but the " + std::to_string(o.deposition.rest_steps) +
            " steps with no particle moving more than " + number_text(o.deposition.rest_displacement_m) + " m were not completed";
    }
    std::cerr << "warning: deposit: the aggregate did not come to rest within " << number_text(o.deposition.max_time_s)
              << " s: " << why << "; the output holds the state at the time limit (--max-time-s)\n";
  }
  return 0;
}

}  // namespace

Command add_deposit(CLI::App& app) {
  auto o = std::make_shared<DepositCliOptions>();
  CLI::App* sub = app.add_subcommand(
      "deposit", "Drop an aggregate onto the substrate with a scene's physics until it rests, and write it");
  sub->add_option("scene", o->scene, "Scene file giving the physics (and the aggregate, unless --aggregate or -n)")
      ->required();
  sub->add_option("--set", o->sets, "Override a scene value: dotted.key=value (repeatable)");
  sub->add_option("--aggregate", o->aggregate,
                  "Aggregate file to deposit instead of the scene's (format from the extension)");
  sub->add_option("--length-unit-m", o->length_unit_m,
                  "Metres per unit of the --aggregate file (default: the scene's particle radius)");
  sub->add_option("-n,--particles", o->n, "Generate a fractal aggregate of this many spheres instead (>= 2)");
  o->df_option = sub->add_option("--df", o->df, "Fractal dimension of the generated aggregate")->capture_default_str();
  o->kf_option = sub->add_option("--kf", o->kf, "Fractal prefactor of the generated aggregate")->capture_default_str();
  o->seed_option =
      non_negative(sub->add_option("--seed", o->seed, "Seed of the generated aggregate")->capture_default_str());
  non_negative(sub->add_option("--rotation-seed", o->rotation_seed, "Seed of the uniformly random orientation (default 1)"));
  sub->add_option("--rotation", o->rotation, "Orientation as a rotation vector ax,ay,az in rad (0,0,0: as given)");
  sub->add_option("--speed", o->deposition.speed_m_s, "Initial downward speed of every particle, m/s")->capture_default_str();
  sub->add_option("--start-gap", o->deposition.start_gap_R, "Start gap under the lowest sphere, in units of R")
      ->capture_default_str();
  sub->add_option("--ke-per-particle-J", o->deposition.ke_per_particle_J,
                  "At rest when the kinetic energy per particle stays below this")
      ->capture_default_str();
  non_negative(
      sub->add_option("--rest-steps", o->deposition.rest_steps, "... for this many consecutive steps, with a particle on the substrate")
          ->capture_default_str());
  sub->add_option("--rest-displacement-m", o->deposition.rest_displacement_m,
                  "... in which no particle moves farther than this, m")
      ->capture_default_str();
  sub->add_option("--max-time-s", o->deposition.max_time_s, "Time limit, s")->capture_default_str();
  sub->add_option("-o,--out", o->out, "Deposited aggregate (.txt/.dat Mackowski, .vtk, .csv/.xyz; units of R)")
      ->required();
  sub->add_option("--necks-out", o->necks_out, "CSV of the necks intact at the end (particle_i,particle_j)");
  sub->add_flag("-q,--quiet", o->quiet, "No progress lines on stderr");
  sub->footer(
      "Also writes <OUT folder>/<OUT name without extension>.summary.json and prints it. Exit codes: 0 done\n"
      "(came_to_rest in the summary says whether it settled), 2 bad input, 3 unstable simulation, 130 interrupted.");
  return [sub, o]() { return sub->parsed() ? run_deposit(*o) : -1; };
}

}  // namespace sootfit::cli
