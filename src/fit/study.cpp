// The "error against run time" study: fidelity sweeps of one scene and the
// optimiser-pipeline comparison by synthetic recovery (study.hpp).
#include "sootfit/fit/study.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>
#include <stdexcept>

#include "sootfit/afm/experiment.hpp"
#include "sootfit/core/atomic_file.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/dem/time_step.hpp"
#include "sootfit/fit/forward_model.hpp"
#include "sootfit/fit/study_support.hpp"

namespace sootfit::fit {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kDt = "dt_fraction";
constexpr const char* kSpeed = "speed_factor";
constexpr const char* kCutoff = "cutoff_gap_R";
constexpr const char* kFilter = "filter_every_steps";
constexpr const char* kStep = "step_factor";
constexpr const char* kForceTolerance = "force_tolerance_factor";
constexpr const char* kMinStep = "min_step_factor";

std::string num(double v, int digits = 4) { return study_number(v, digits); }
std::string percent(double fraction) { return study_percent(fraction); }

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? kUnknown : s / static_cast<double>(v.size());
}

// ---------------------------------------------------------------- scene edits

// The scene file with the overrides applied, read once.
struct Base {
  std::string path;
  std::string text;
  json doc;
  std::vector<std::string> set_keys;  // the keys --set gave
  afm::Scene scene;
  double limit_s = 0.0;  // stability limit of dt
  double dt_s = 0.0;     // the scene's dt (given or automatic)
};

Base load_base(const std::string& path, const std::vector<io::SceneOverride>& overrides) {
  Base b;
  SceneDocument file = read_scene_document(path);
  b.path = path;
  b.text = std::move(file.text);
  b.doc = std::move(file.doc);
  for (const io::SceneOverride& o : overrides) {
    io::set_dotted(b.doc, o.key, o.value, path);
    b.set_keys.push_back(o.key);
  }
  b.scene = io::read_scene_json(b.doc, path, b.text, b.set_keys);
  if (!b.scene.tip || !b.scene.protocol) throw InputError(path, "tip", "the fidelity study needs a scene with a tip and a protocol");
  const dem::TimeStepEstimate e = dem::estimate_time_step(b.scene.dem);
  b.limit_s = e.dt_stability_limit_s;
  b.dt_s = dem::time_step_of(b.scene.dem);
  return b;
}

const json* number_at(const json& doc, const std::string& key) {
  const json* v = io::find_dotted(doc, key);
  return v && v->is_number() ? v : nullptr;
}

// Multiplies a number that is present.
void scale_key(json& doc, const std::string& key, double factor, const std::string& file) {
  if (const json* v = number_at(doc, key)) io::set_dotted(doc, key, v->get<double>() * factor, file);
}

// Multiplies a step count (rounded, at least 1); `fallback` < 0: only when present.
void scale_count(json& doc, const std::string& key, double factor, double fallback, const std::string& file) {
  const json* v = number_at(doc, key);
  if (!v && fallback < 0) return;
  const double base = v ? v->get<double>() : fallback;
  io::set_dotted(doc, key, std::max<std::int64_t>(1, std::llround(base * factor)), file);
}

struct Variant {
  FidelityRow row;
  json doc;
  double to_reference_time = 1.0;  // this run's time times this = the reference's time at the same tip height
};

// Marks the reference (the smallest value, or the largest) of one knob's variants.
std::vector<Variant> mark_reference(std::vector<Variant> v, bool largest) {
  std::sort(v.begin(), v.end(), [](const Variant& a, const Variant& b) { return a.row.value < b.row.value; });
  if (!v.empty()) (largest ? v.back() : v.front()).row.reference = true;
  return v;
}

Variant variant(const Base& b, const std::string& knob, double value, const std::string& setting) {
  Variant v;
  v.doc = b.doc;
  v.row.knob = knob;
  v.row.value = value;
  v.row.setting = setting;
  return v;
}

std::vector<Variant> dt_variants(const Base& b, const FidelityOptions& o) {
  std::vector<double> fractions = o.dt_fractions;
  const double own = b.dt_s / b.limit_s;
  const bool listed = std::any_of(fractions.begin(), fractions.end(), [&](double f) { return std::abs(f - own) < 1e-6 * own; });
  if (o.include_scene_dt && !listed && own < 1.0) fractions.push_back(own);
  std::vector<Variant> out;
  for (double f : fractions) {
    const double dt = f * b.limit_s;
    Variant v = variant(b, kDt, f, "dt = " + num(dt) + " s");
    v.row.scene_value = std::abs(f - own) < 1e-6 * own;
    io::set_dotted(v.doc, "time.dt_s", v.row.scene_value ? b.dt_s : dt, b.path);
    scale_count(v.doc, "time.steps", b.dt_s / dt, -1, b.path);
    scale_count(v.doc, "output.sample_every_steps", b.dt_s / dt, 100, b.path);
    out.push_back(std::move(v));
  }
  return mark_reference(std::move(out), false);
}

// The same tip path, k times faster.
void speed_up(json& doc, double k, const std::string& file) {
  const json* profile = io::find_dotted(doc, "protocol.profile");
  if (profile && *profile == "smooth_reversal") {
    const json* c = number_at(doc, "protocol.sharpness_1_s");
    io::set_dotted(doc, "protocol.sharpness_1_s", (c ? c->get<double>() : 1e8) * k, file);
    scale_key(doc, "protocol.speed_m_s", k, file);
    scale_key(doc, "protocol.t_rev_s", 1.0 / k, file);
    scale_key(doc, "protocol.duration_s", 1.0 / k, file);
  } else {
    scale_key(doc, "protocol.approach_speed_m_s", k, file);
    scale_key(doc, "protocol.retract_speed_m_s", k, file);
    scale_key(doc, "protocol.dwell_s", 1.0 / k, file);
    scale_key(doc, "protocol.turnaround_s", 1.0 / k, file);
  }
  scale_key(doc, "time.duration_s", 1.0 / k, file);
  scale_count(doc, "time.steps", 1.0 / k, -1, file);
  scale_count(doc, "output.sample_every_steps", 1.0 / k, 100, file);
}

std::vector<Variant> speed_variants(const Base& b, const FidelityOptions& o, std::vector<std::string>& notes) {
  std::vector<Variant> out;
  if (b.scene.quasi_static) {
    notes.push_back("speed_factor: skipped, the quasi-static protocol has no speed");
    return out;
  }
  if (o.speed_factors.empty()) return out;
  const double slowest = *std::min_element(o.speed_factors.begin(), o.speed_factors.end());
  const double v0 = b.scene.protocol->approach_speed_m_s();
  for (double k : o.speed_factors) {
    if (!(k > 0)) throw InputError("command line", "speed factor " + num(k), "expected a factor > 0");
    Variant v = variant(b, kSpeed, k, "v = " + num(v0 * k) + " m/s");
    v.row.scene_value = k == 1.0;
    speed_up(v.doc, k, b.path);
    v.to_reference_time = k / slowest;
    out.push_back(std::move(v));
  }
  return mark_reference(std::move(out), false);
}

std::vector<Variant> cutoff_variants(const Base& b, const FidelityOptions& o, std::vector<std::string>& notes) {
  std::vector<Variant> out;
  if (!io::find_dotted(b.doc, "hamaker")) {
    notes.push_back("cutoff_gap_R: skipped, the scene has no hamaker block");
    return out;
  }
  const double R = b.scene.dem.particles.radius_m;
  const json* own = number_at(b.doc, "hamaker.cutoff_gap_m");
  for (double m : o.cutoff_multiples) {
    Variant v = variant(b, kCutoff, m, "cutoff gap = " + num(m * R) + " m");
    v.row.scene_value = own && std::abs(own->get<double>() - m * R) < 1e-9 * R;
    io::set_dotted(v.doc, "hamaker.cutoff_gap_m", v.row.scene_value ? own->get<double>() : m * R, b.path);
    out.push_back(std::move(v));
  }
  return mark_reference(std::move(out), true);
}

std::vector<Variant> filter_variants(const Base& b, const FidelityOptions& o, std::vector<std::string>& notes) {
  std::vector<Variant> out;
  if (b.scene.cantilever.mode != afm::CantileverMode::Filter) {
    notes.push_back("filter_every_steps: skipped, the scene's cantilever is not in filter mode");
    return out;
  }
  for (int n : o.filter_every_steps) {
    Variant v = variant(b, kFilter, n, "filter input every " + std::to_string(n) + " steps (" + num(n * b.dt_s) + " s)");
    v.row.scene_value = n == b.scene.cantilever.filter_every_steps;
    io::set_dotted(v.doc, "cantilever.filter_every_steps", n, b.path);
    out.push_back(std::move(v));
  }
  return mark_reference(std::move(out), false);
}

// A quasi-static knob: `factor` times the scene's protocol step, force
// tolerance or minimum step, keeping min_step_m <= step_m <= max_step_m.
std::vector<Variant> quasi_static_variants(const Base& b, const std::vector<double>& factors, const std::string& knob) {
  std::vector<Variant> out;
  if (!b.scene.quasi_static) return out;
  const afm::QuasiStaticPath& q = *b.scene.quasi_static;
  for (double k : factors) {
    if (!(k > 0)) throw InputError("command line", knob + " " + num(k), "expected a factor > 0");
    double step = q.step_m, min_step = q.min_step_m, max_step = q.max_step_m, tolerance = q.force_tolerance_N;
    if (knob == kStep) step *= k, max_step *= k, min_step = std::min(min_step, step);
    if (knob == kMinStep) min_step = std::min(min_step * k, step);
    if (knob == kForceTolerance) tolerance *= k;
    const std::string what = knob == kStep ? "step_m = " + num(step) + " m"
                             : knob == kMinStep ? "min_step_m = " + num(min_step) + " m"
                                                : "force_tolerance_N = " + num(tolerance) + " N";
    Variant v = variant(b, knob, k, what);
    v.row.scene_value = k == 1.0;
    io::set_dotted(v.doc, "protocol.step_m", step, b.path);
    io::set_dotted(v.doc, "protocol.min_step_m", min_step, b.path);
    io::set_dotted(v.doc, "protocol.max_step_m", max_step, b.path);
    io::set_dotted(v.doc, "protocol.force_tolerance_N", tolerance, b.path);
    out.push_back(std::move(v));
  }
  return mark_reference(std::move(out), false);
}

// ---------------------------------------------------------------- runs

struct Run {
  std::vector<double> time_s, path_z_m, force_N;
  std::vector<double> snaps_at;  // quasi-static: the base travel of each snap
  double step_m = 0.0;           // quasi-static: the scene's step_m
  std::uint64_t steps = 0;
  double wall_seconds = 0.0;
  double cpu_seconds = 0.0;
  bool complete = true;
  std::string failure;
};

// One forward run; the times cover building the experiment and running it.
Run run_document(const Base& b, const json& doc, const FidelityOptions& o) {
  const afm::Scene scene = io::read_scene_json(doc, b.path, b.text, b.set_keys);
  afm::RunOptions options;
  options.stop = o.stop;
  if (o.progress) options.progress = o.progress;
  const TimedRun t = timed_run(scene, options);
  Run r;
  r.failure = t.failure;
  r.wall_seconds = t.wall_seconds;
  r.cpu_seconds = t.cpu_seconds;
  if (!t.failure.empty()) return r;
  const afm::ExperimentResult& result = t.result;
  r.steps = result.steps_done;
  r.complete = result.complete;
  double travel_m = 0.0;  // a quasi-static curve's axis: the base travel along the path
  for (const afm::CurveSample& s : result.curve) {
    if (result.quasi_static && !r.path_z_m.empty()) travel_m += std::abs(s.base_z_m - r.path_z_m.back());
    r.time_s.push_back(result.quasi_static ? travel_m : s.time_s);
    r.path_z_m.push_back(s.base_z_m);
    r.force_N.push_back(s.force_apparent_N);
  }
  for (const afm::SnapEvent& e : result.events) r.snaps_at.push_back(r.time_s[e.row_after]);
  if (scene.quasi_static) r.step_m = scene.quasi_static->step_m;
  return r;
}

std::vector<double> scaled(const std::vector<double>& v, double factor) {
  std::vector<double> out(v);
  for (double& x : out) x *= factor;
  return out;
}

// Largest difference of the tip path heights at matched points, relative to the path's span.
double path_mismatch(const Run& ref, const Run& test, double to_reference_time) {
  const std::vector<double> axis = scaled(test.time_s, to_reference_time);
  const auto [lo, hi] = std::minmax_element(ref.path_z_m.begin(), ref.path_z_m.end());
  double worst = 0.0;
  for (std::size_t i = 0; i < ref.time_s.size(); ++i)
    worst = std::max(worst, std::abs(interpolate(axis, test.path_z_m, ref.time_s[i]) - ref.path_z_m[i]));
  return *hi > *lo ? worst / (*hi - *lo) : 0.0;
}

void score(FidelityRow& row, const Run& ref, const Run& test, double to_reference_time) {
  row.wall_seconds = test.wall_seconds;
  row.cpu_seconds = test.cpu_seconds;
  row.steps = test.steps;
  row.failure = !test.failure.empty() ? test.failure : ref.failure.empty() ? "" : "reference failed: " + ref.failure;
  if (!row.failure.empty() || test.time_s.empty() || ref.time_s.empty()) {
    row.rms_error_rel = row.max_error_rel = kUnknown;
    return;
  }
  // Quasi-static: away from the snaps of either curve, by two of the coarser steps.
  std::vector<double> snaps = ref.snaps_at;
  snaps.insert(snaps.end(), test.snaps_at.begin(), test.snaps_at.end());
  const CurveError e = curve_error(ref.time_s, ref.force_N, scaled(test.time_s, to_reference_time), test.force_N, snaps,
                                   2.0 * std::max(ref.step_m, test.step_m));
  row.rms_error_rel = e.rms_rel;
  row.max_error_rel = e.max_rel;
  row.peak_force_N = e.peak_N;
}

std::string run_line(const FidelityRow& row) {
  std::string line = row.knob + " " + num(row.value) + (row.reference ? " (reference)" : "") + ", " + row.setting + ": " +
                     std::to_string(row.steps) + " steps, " + num(row.wall_seconds, 3) + " s (CPU " + num(row.cpu_seconds, 3) + " s)";
  if (!row.failure.empty()) return line + ", FAILED: " + row.failure;
  return line + ", max error " + percent(row.max_error_rel) + ", RMS " + percent(row.rms_error_rel);
}

// Runs (or reuses: an identical document gives an identical run) one document.
const Run& cached_run(const Base& b, const json& doc, const FidelityOptions& o, std::map<std::string, Run>& cache) {
  const std::string key = doc.dump();
  auto it = cache.find(key);
  if (it == cache.end()) it = cache.emplace(key, run_document(b, doc, o)).first;
  return it->second;
}

// One knob, reference first; false when interrupted.
bool sweep(const Base& b, const FidelityOptions& o, const std::vector<Variant>& variants, std::map<std::string, Run>& cache,
           FidelityStudy& study) {
  const auto ref = std::find_if(variants.begin(), variants.end(), [](const Variant& v) { return v.row.reference; });
  if (ref == variants.end()) return true;
  const Run& reference = cached_run(b, ref->doc, o, cache);
  if (!reference.complete) return false;
  for (const Variant& v : variants) {
    if (o.stop && o.stop->load()) return false;
    const Run& run = cached_run(b, v.doc, o, cache);
    if (!run.complete) return false;
    FidelityRow row = v.row;
    score(row, reference, run, v.to_reference_time / ref->to_reference_time);
    if (v.to_reference_time != ref->to_reference_time && run.failure.empty() && reference.failure.empty()) {
      const double mismatch = path_mismatch(reference, run, v.to_reference_time / ref->to_reference_time);
      if (mismatch > 0.01) study.notes.push_back(row.knob + " " + num(row.value) + ": the tip paths differ by " + percent(mismatch) + " of their span");
    }
    if (o.log) o.log(run_line(row));
    study.rows.push_back(row);
  }
  return true;
}

// A time step with a clearly smaller error than a finer one (half of it, the
// finer one above the tolerance): the curve does not converge smoothly in dt.
void dt_convergence_note(FidelityStudy& study) {
  const FidelityRow* worse = nullptr;
  for (const FidelityRow& r : study.rows) {
    if (r.knob != kDt || !std::isfinite(r.max_error_rel)) continue;
    if (worse && r.max_error_rel < 0.5 * worse->max_error_rel) {
      study.notes.push_back("dt_fraction: the error is not monotone in dt (" + percent(worse->max_error_rel) + " at " +
                            num(worse->value) + ", " + percent(r.max_error_rel) + " at " + num(r.value) +
                            "): the curve depends on the step beyond a smooth discretisation error (contact events, a "
                            "bifurcation of the aggregate's response), so the reference itself is not shown to be converged");
      return;
    }
    if (r.max_error_rel > study.tolerance && (!worse || r.max_error_rel > worse->max_error_rel)) worse = &r;
  }
}

}  // namespace

CurveError curve_error(const std::vector<double>& ref_axis, const std::vector<double>& ref_force,
                       const std::vector<double>& axis, const std::vector<double>& force,
                       const std::vector<double>& skip_near, double skip_within) {
  CurveError e;
  for (double f : ref_force) e.peak_N = std::max(e.peak_N, std::abs(f));
  double sum = 0.0, worst = 0.0;
  std::size_t counted = 0;
  for (std::size_t i = 0; i < ref_axis.size(); ++i) {
    const bool near_snap = std::any_of(skip_near.begin(), skip_near.end(),
                                       [&](double at) { return std::abs(ref_axis[i] - at) <= skip_within; });
    if (near_snap) continue;
    ++counted;
    const double d = std::abs(interpolate(axis, force, ref_axis[i]) - ref_force[i]);
    sum += d * d;
    worst = std::max(worst, d);
  }
  const double n = static_cast<double>(std::max<std::size_t>(1, counted));
  e.rms_rel = e.peak_N > 0 ? std::sqrt(sum / n) / e.peak_N : kUnknown;
  e.max_rel = e.peak_N > 0 ? worst / e.peak_N : kUnknown;
  return e;
}

FidelityStudy run_fidelity_study(const std::string& scene_path, const FidelityOptions& options) {
  const Base b = load_base(scene_path, options.overrides);
  FidelityStudy study;
  study.scene = scene_path;
  for (const io::SceneOverride& o : options.overrides) study.overrides.push_back(o.key + "=" + o.value.dump());
  study.dt_stability_limit_s = b.limit_s;
  study.scene_dt_s = b.dt_s;
  study.tolerance = options.tolerance;
  study.timing_tolerance = options.timing_tolerance;
  const std::vector<std::vector<Variant>> knobs = {dt_variants(b, options), speed_variants(b, options, study.notes),
                                                   cutoff_variants(b, options, study.notes),
                                                   filter_variants(b, options, study.notes),
                                                   quasi_static_variants(b, options.step_factors, kStep),
                                                   quasi_static_variants(b, options.force_tolerance_factors, kForceTolerance),
                                                   quasi_static_variants(b, options.min_step_factors, kMinStep)};
  std::map<std::string, Run> cache;
  for (const std::vector<Variant>& variants : knobs) {
    if (!sweep(b, options, variants, cache, study)) {
      study.complete = false;
      break;
    }
  }
  dt_convergence_note(study);
  return study;
}

std::vector<std::string> study_knobs(const FidelityStudy& study) {
  std::vector<std::string> knobs;
  for (const FidelityRow& r : study.rows)
    if (std::find(knobs.begin(), knobs.end(), r.knob) == knobs.end()) knobs.push_back(r.knob);
  return knobs;
}

const FidelityRow* recommended(const FidelityStudy& study, const std::string& knob) {
  std::vector<const FidelityRow*> ok;
  for (const FidelityRow& r : study.rows)
    if (r.knob == knob && r.max_error_rel < study.tolerance) ok.push_back(&r);
  if (ok.empty()) return nullptr;
  double fastest = ok.front()->cpu_seconds;
  for (const FidelityRow* r : ok) fastest = std::min(fastest, r->cpu_seconds);
  // CPU times within the timing tolerance of the fastest count as equal: the most accurate of those.
  const FidelityRow* best = nullptr;
  for (const FidelityRow* r : ok)
    if (r->cpu_seconds <= fastest * (1.0 + study.timing_tolerance) && (!best || r->max_error_rel < best->max_error_rel)) best = r;
  return best;
}

// ---------------------------------------------------------------- fidelity report

namespace {

const FidelityRow* reference_row(const FidelityStudy& study, const std::string& knob) {
  for (const FidelityRow& r : study.rows)
    if (r.knob == knob && r.reference) return &r;
  return nullptr;
}

std::string knob_title(const std::string& knob) {
  if (knob == kDt) return "time step (fraction of the stability limit)";
  if (knob == kSpeed) return "simulated tip speed (factor on the scene's speed; compared at equal tip displacement)";
  if (knob == kCutoff) return "pair-list and Hamaker cut-off gap (multiples of the particle radius R)";
  if (knob == kFilter) return "cantilever filter input sampling (every n steps)";
  if (knob == kStep) return "quasi-static base step (factor on the scene's step_m and max_step_m)";
  if (knob == kForceTolerance) return "quasi-static equilibrium tolerance (factor on the scene's force_tolerance_N)";
  if (knob == kMinStep) return "quasi-static snap location (factor on the scene's min_step_m)";
  return knob;
}

std::string knob_table(const FidelityStudy& study, const std::string& knob) {
  const FidelityRow* ref = reference_row(study, knob);
  std::ostringstream o;
  o << "## " << knob << ": " << knob_title(knob) << "\n\n";
  if (ref) o << "Reference peak |force|: " << num(ref->peak_force_N) << " N.\n\n";
  o << "| value | setting | steps | wall s | CPU s | speed-up (CPU) | RMS error | max error |\n|---|---|---|---|---|---|---|---|\n";
  for (const FidelityRow& r : study.rows) {
    if (r.knob != knob) continue;
    const std::string tags = std::string(r.reference ? " (reference)" : "") + (r.scene_value ? " (scene)" : "");
    o << "| " << num(r.value) << tags << " | " << r.setting << " | " << r.steps << " | " << num(r.wall_seconds, 3) << " | "
      << num(r.cpu_seconds, 3) << " | " << (ref && r.cpu_seconds > 0 ? num(ref->cpu_seconds / r.cpu_seconds, 3) + "x" : "n/a") << " | ";
    if (r.failure.empty())
      o << percent(r.rms_error_rel) << " | " << percent(r.max_error_rel) << " |\n";
    else
      o << "failed | " << r.failure << " |\n";
  }
  return o.str() + "\n";
}

std::string recommendation_line(const FidelityStudy& study) {
  std::string line = "**Recommendation** (the cheapest setting per knob whose max error stays under " +
                     percent(study.tolerance) + " of the peak force):";
  const std::vector<std::string> knobs = study_knobs(study);
  for (std::size_t k = 0; k < knobs.size(); ++k) {
    const FidelityRow* r = recommended(study, knobs[k]);
    const FidelityRow* ref = reference_row(study, knobs[k]);
    line += std::string(k ? ";" : "") + " " + knobs[k] + " ";
    if (!r) {
      line += "none";
      continue;
    }
    if (r->reference) {
      line += num(r->value) + " (the reference: no setting that is cheaper by more than the timing tolerance stays under the tolerance)";
      continue;
    }
    line += num(r->value) + " (" + r->setting + ", max error " + percent(r->max_error_rel) +
            (ref && r->cpu_seconds > 0 ? ", " + num(ref->cpu_seconds / r->cpu_seconds, 3) + "x less CPU time than the reference" : "") + ")";
  }
  return line + ". Cost is the CPU time of the run (the wall time of a shared machine depends on its load); CPU times within " +
         percent(study.timing_tolerance) + " of the cheapest qualifying one count as equal, and the most accurate of them is taken.";
}

}  // namespace

std::string fidelity_csv(const FidelityStudy& study) {
  std::ostringstream o;
  o << "knob,value,wall_seconds,steps,rms_error_rel,max_error_rel\n" << std::setprecision(6);
  for (const FidelityRow& r : study.rows)
    o << r.knob << ',' << r.value << ',' << r.wall_seconds << ',' << r.steps << ',' << r.rms_error_rel << ',' << r.max_error_rel << '\n';
  return o.str();
}

std::string fidelity_markdown(const FidelityStudy& study) {
  std::ostringstream o;
  o << "# Fidelity study: error against run time\n\nScene: `" << study.scene << "`";
  for (const std::string& s : study.overrides) o << ", `--set " << s << "`";
  o << ".\n\nTime-step stability limit " << num(study.dt_stability_limit_s) << " s; the scene's time step "
    << num(study.scene_dt_s) << " s (" << num(study.scene_dt_s / study.dt_stability_limit_s, 3) << " of the limit).\n\n"
    << "Each knob is varied on its own, the others at the scene's settings. Errors are those of the apparent force "
       "(`force_apparent_N`) against the knob's reference (its finest setting), on the reference's samples (the other "
       "curve interpolated linearly), as the RMS and the maximum of the difference relative to the reference's peak "
       "|force|. The speed knob compares at equal tip displacement: each curve is put on the time at the reference "
       "speed, t v / v_ref, where the tip heights coincide; the other knobs compare on time, except on a quasi-static scene, where every curve is compared on the base travel along its path (it has no time), leaving out the samples within two steps (the coarser step_m of the two curves) of a snap of either curve: a snap is located to within a step, so its force jump moves by up to a step from one setting to the next. Wall and CPU time: building "
       "the experiment and running it, one run per setting (identical settings are run once).\n\n";
  if (!study.complete) o << "**INCOMPLETE: interrupted**\n\n";
  for (const std::string& knob : study_knobs(study)) o << knob_table(study, knob);
  o << "## Recommendation\n\n" << recommendation_line(study) << "\n";
  if (!study.notes.empty()) {
    o << "\n## Notes\n\n";
    for (const std::string& n : study.notes) o << "- " << n << "\n";
  }
  return o.str();
}

// ---------------------------------------------------------------- gnuplot

namespace {

// A gnuplot single-quoted string.
std::string gp_string(const std::string& text) {
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("''") : std::string(1, c == '\n' ? ' ' : c);
  return out + "'";
}

std::string shell_word(const std::string& text) {
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// A fresh folder under the temporary directory, removed afterwards.
class Scratch {
 public:
  Scratch() {
    std::string pattern = (fs::temp_directory_path() / "sootfit-study-XXXXXX").string();
    if (!::mkdtemp(pattern.data())) throw std::runtime_error("cannot create a temporary folder for gnuplot");
    path_ = pattern;
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  ~Scratch() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  std::string write(const std::string& name, const std::string& text) const {
    const std::string p = (path_ / name).string();
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }

 private:
  fs::path path_;
};

std::string plot_preamble(const std::string& output) {
  return "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n  set terminal pngcairo size 1000,650 enhanced font 'Sans,11'\n"
         "} else {\n  set terminal png size 1000,650\n}\nset output " + gp_string(output) +
         "\nset datafile missing '?'\nset grid lc rgb '#dddddd'\nset logscale xy\nset format y '%g'\nset format x '%g'\n"
         "set key outside right top noenhanced\n";
}

// Runs the script (after the preamble) and renames its PNG onto png_path.
void run_gnuplot(const Scratch& scratch, const std::string& body, const std::string& png_path) {
  const std::string tmp = create_temporary_file(png_path);
  const std::string script = scratch.write("plot.gp", plot_preamble(tmp) + body + "unset output\n");
  const std::string log = scratch.write("gnuplot.log", "");
  const int status = std::system(("gnuplot " + shell_word(script) + " </dev/null >/dev/null 2>" + shell_word(log)).c_str());
  std::array<char, 8> head{};
  std::ifstream(tmp, std::ios::binary).read(head.data(), head.size());
  static constexpr std::array<char, 8> kPng{'\x89', 'P', 'N', 'G', '\r', '\n', '\x1a', '\n'};
  if (status != 0 || head != kPng) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    std::ostringstream text;
    text << std::ifstream(log).rdbuf();
    throw std::runtime_error("gnuplot did not write " + png_path + " (status " + std::to_string(status) + "): " + text.str());
  }
  commit_temporary(tmp, png_path);
}

bool plottable(double x, double y) { return std::isfinite(x) && std::isfinite(y) && x > 0 && y > 0; }

// The rows of one knob that a log-log plot can show: wall, max, rms, value.
std::string knob_data(const FidelityStudy& study, const std::string& knob) {
  std::ostringstream o;
  o << std::setprecision(10);
  for (const FidelityRow& r : study.rows)
    if (r.knob == knob && !r.reference && plottable(r.wall_seconds, r.max_error_rel))
      o << r.wall_seconds << ' ' << r.max_error_rel << ' ' << (r.rms_error_rel > 0 ? num(r.rms_error_rel, 10) : "?") << ' ' << num(r.value) << '\n';
  return o.str();
}

void write_fidelity_plot(const std::string& png_path, const FidelityStudy& study) {
  Scratch scratch;
  std::ostringstream gp;
  gp << "set title " << gp_string("Fidelity study: " + fs::path(study.scene).filename().string() + " (references omitted: zero error)")
     << " noenhanced\nset xlabel 'wall time of the forward run (s)'\nset ylabel 'apparent-force error / reference peak |force|'\n";
  std::vector<std::string> series;
  int colour = 1;
  for (const std::string& knob : study_knobs(study)) {
    const std::string rows = knob_data(study, knob);
    if (rows.empty()) continue;
    const std::string file = gp_string(scratch.write(knob + ".dat", rows));
    const std::string lt = std::to_string(colour++);
    series.push_back(file + " using 1:2 with linespoints pt 7 lw 2 lc " + lt + " title " + gp_string(knob + " (max)"));
    series.push_back(file + " using 1:3 with linespoints pt 6 dt 2 lc " + lt + " title " + gp_string(knob + " (RMS)"));
    series.push_back(file + " using 1:2:4 with labels offset 0.8,0.6 font ',9' tc lt " + lt + " notitle");
  }
  if (series.empty()) {
    gp << "unset logscale\nset label 'no non-zero errors to plot' at graph 0.5,0.5 center\nplot [0:1][0:1] -1 notitle\n";
  } else {
    gp << "plot ";
    for (const std::string& s : series) gp << s << ", \\\n     ";
    gp << num(study.tolerance) << " with lines dt 3 lc rgb '#000000' title " << gp_string(percent(study.tolerance) + " tolerance") << "\n";
  }
  run_gnuplot(scratch, gp.str(), png_path);
}

}  // namespace

void write_fidelity_report(const std::string& dir, const FidelityStudy& study) {
  fs::create_directories(dir);
  write_file_atomic((fs::path(dir) / "study.csv").string(), fidelity_csv(study));
  write_file_atomic((fs::path(dir) / "study.md").string(), fidelity_markdown(study));
  write_fidelity_plot((fs::path(dir) / "study.png").string(), study);
}

// ---------------------------------------------------------------- pipelines

namespace {

StageSpec stage(const std::string& method, long evaluations) {
  StageSpec s;
  s.method = method;
  s.max_evaluations = evaluations;
  return s;
}

StageSpec ceres_stage(const FitConfig& config, const PipelineBudgets& budgets) {
  StageSpec s = stage("ceres", budgets.ceres_evaluations);
  s.max_iterations = budgets.ceres_iterations;
  s.relative_step = 0.01;
  for (const StageSpec& c : config.pipeline)
    if (c.method == "ceres") s.relative_step = c.relative_step;
  if (budgets.relative_step > 0) s.relative_step = budgets.relative_step;
  return s;
}

std::string stages_text(const PipelineSpec& p) {
  std::string text;
  for (const StageSpec& s : p.stages) {
    text += (text.empty() ? "" : " > ") + s.method + " (" +
            (s.method == "ceres" ? std::to_string(s.max_iterations) + " iterations, step " + num(s.relative_step) + ", "
                                 : std::string()) +
            std::to_string(s.max_evaluations) + " runs)";
  }
  return text;
}

PipelineRow summarise(const PipelineSpec& p, RecoveryResult r) {
  PipelineRow row;
  row.pipeline = p;
  std::vector<double> errors, coverage;
  for (const ParameterRecovery& q : r.parameters) {
    errors.push_back(q.relative_error);
    coverage.push_back(q.coverage);
  }
  row.mean_relative_error = mean(errors);
  row.coverage = mean(coverage);
  row.mean_evaluations = mean(std::vector<double>(r.evaluations.begin(), r.evaluations.end()));
  row.mean_wall_seconds = mean(r.wall_seconds);
  row.recovery = std::move(r);
  return row;
}

}  // namespace

std::vector<PipelineSpec> default_pipelines(const FitConfig& config, const PipelineBudgets& b) {
  const StageSpec ceres = ceres_stage(config, b);
  return {{"ceres", {ceres}},
          {"LN_BOBYQA", {stage("LN_BOBYQA", b.local_evaluations)}},
          {"LN_SBPLX", {stage("LN_SBPLX", b.local_evaluations)}},
          {"GN_DIRECT_L+ceres", {stage("GN_DIRECT_L", b.global_evaluations), ceres}},
          {"GN_CRS2_LM+LN_BOBYQA", {stage("GN_CRS2_LM", b.global_evaluations), stage("LN_BOBYQA", b.local_evaluations)}}};
}

PipelineStudy run_pipeline_study(const FitConfig& config, const std::vector<PipelineSpec>& pipelines,
                                 const RecoveryOptions& options) {
  PipelineStudy study;
  study.config = config.path;
  study.noise_N = options.noise_N;
  study.seeds = options.seeds;
  for (const PipelineSpec& p : pipelines) {
    if (options.stop && options.stop->load()) {
      study.complete = false;
      break;
    }
    if (options.log) options.log(p.name + ": " + stages_text(p));
    FitConfig c = config;
    c.pipeline = p.stages;
    RecoveryOptions o = options;
    if (!options.cache_folder.empty()) o.cache_folder = (std::filesystem::path(options.cache_folder) / p.name).string();
    if (options.log) o.log = [&](const std::string& line) { options.log(p.name + ": " + line); };
    study.rows.push_back(summarise(p, run_recovery(c, o)));
    const PipelineRow& row = study.rows.back();
    study.complete = study.complete && row.recovery.complete;
    if (options.log)
      options.log(p.name + ": mean relative error " + percent(row.mean_relative_error) + ", coverage " + num(row.coverage, 3) +
                  ", " + num(row.mean_evaluations, 4) + " runs, " + num(row.mean_wall_seconds, 3) + " s per fit");
  }
  return study;
}

std::string pipelines_csv(const PipelineStudy& study) {
  std::ostringstream o;
  o << "pipeline,stages,mean_relative_error,coverage,evaluations,wall_seconds\n" << std::setprecision(6);
  for (const PipelineRow& r : study.rows)
    o << r.pipeline.name << ",\"" << stages_text(r.pipeline) << "\"," << r.mean_relative_error << ',' << r.coverage << ','
      << r.mean_evaluations << ',' << r.mean_wall_seconds << '\n';
  return o.str();
}

namespace {

std::string parameter_table(const PipelineStudy& study) {
  std::ostringstream o;
  o << "| pipeline | parameter | truth | mean fitted | relative error | mean stderr | coverage | not identifiable (seeds) |\n"
       "|---|---|---|---|---|---|---|---|\n";
  for (const PipelineRow& r : study.rows)
    for (const ParameterRecovery& p : r.recovery.parameters)
      o << "| " << r.pipeline.name << " | `" << p.name << "` | " << num(p.truth) << " | " << num(p.mean_fitted, 5) << " | "
        << percent(p.relative_error) << " | " << num(p.mean_stderr, 3) << " | " << num(p.coverage, 3) << " | "
        << p.not_identifiable << " |\n";
  return o.str();
}

constexpr double kAcceptableError = 0.05;  // "recovers the truth": mean relative error below 5 %

std::string best_line(const PipelineStudy& study) {
  const PipelineRow* accurate = nullptr;
  const PipelineRow* fastest = nullptr;
  for (const PipelineRow& r : study.rows) {
    if (std::isfinite(r.mean_relative_error) && (!accurate || r.mean_relative_error < accurate->mean_relative_error)) accurate = &r;
    if (r.mean_relative_error < kAcceptableError && (!fastest || r.mean_wall_seconds < fastest->mean_wall_seconds)) fastest = &r;
  }
  if (!accurate) return "No pipeline finished.";
  std::string line = "Lowest error: **" + accurate->pipeline.name + "** (" + percent(accurate->mean_relative_error) + ", " +
                     num(accurate->mean_wall_seconds, 3) + " s per fit). ";
  if (!fastest) return line + "No pipeline recovers the truth to within " + percent(kAcceptableError) + ".";
  return line + "Fastest within " + percent(kAcceptableError) + " mean relative error: **" + fastest->pipeline.name + "** (" +
         num(fastest->mean_wall_seconds, 3) + " s per fit, " + percent(fastest->mean_relative_error) + ").";
}

}  // namespace

std::string pipelines_markdown(const PipelineStudy& study) {
  std::ostringstream o;
  o << "# Optimiser pipelines: synthetic recovery\n\nConfiguration: `" << study.config << "`, its pipeline replaced by each "
    << "of the pipelines below. Noise sigma " << num(study.noise_N) << " N, " << study.seeds << " noise seed(s) per pipeline "
    << "(the same synthetic curves for every pipeline)." << (study.complete ? "" : " **INCOMPLETE: interrupted or out of budget**")
    << "\n\n| pipeline | stages | mean relative error | coverage (95 %) | forward runs per fit | wall s per fit | all fits converged |\n"
       "|---|---|---|---|---|---|---|\n";
  for (const PipelineRow& r : study.rows)
    o << "| " << r.pipeline.name << " | " << stages_text(r.pipeline) << " | " << percent(r.mean_relative_error) << " | "
      << num(r.coverage, 3) << " | " << num(r.mean_evaluations, 4) << " | " << num(r.mean_wall_seconds, 3) << " | "
      << (r.recovery.complete ? "yes" : "no (a budget ran out)") << " |\n";
  o << "\n" << best_line(study) << "\n\nThe mean relative error is the mean over the parameters of the mean over seeds of "
    << "|fitted - truth| / |truth|; coverage is the fraction of seeds whose 95 % interval holds the truth, averaged over "
    << "the parameters. A fit stuck in a wrong minimum can still cover the truth with a huge standard error: read the "
    << "coverage together with the relative error and the standard error below.\n\n## Per parameter\n\n" << parameter_table(study);
  std::vector<std::string> warnings;
  for (const PipelineRow& r : study.rows)
    for (const std::string& w : r.recovery.warnings)
      if (std::find(warnings.begin(), warnings.end(), r.pipeline.name + ": " + w) == warnings.end()) warnings.push_back(r.pipeline.name + ": " + w);
  if (!warnings.empty()) o << "\n## Warnings\n\n";
  for (const std::string& w : warnings) o << "- " << w << "\n";
  return o.str();
}

namespace {

void write_pipeline_plot(const std::string& png_path, const PipelineStudy& study) {
  Scratch scratch;
  std::ostringstream rows;
  rows << std::setprecision(10);
  std::vector<const PipelineRow*> shown;
  for (const PipelineRow& r : study.rows)
    if (plottable(r.mean_wall_seconds, r.mean_relative_error)) shown.push_back(&r);
  std::sort(shown.begin(), shown.end(), [](auto* a, auto* b) { return a->mean_wall_seconds < b->mean_wall_seconds; });
  for (std::size_t n = 0; n < shown.size(); ++n)  // labels alternately above and below, in order of wall time
    rows << shown[n]->mean_wall_seconds << ' ' << shown[n]->mean_relative_error << " \"" << shown[n]->pipeline.name << "\" " << n % 2 << "\n";
  std::ostringstream gp;
  gp << "set title " << gp_string("Optimiser pipelines: " + study.config + ", " + std::to_string(study.seeds) + " seed(s)")
     << " noenhanced\nset xlabel 'wall time per fit (s)'\nset ylabel 'mean relative parameter error'\nunset key\n"
     << "set offsets graph 0.1, graph 0.3, graph 0.2, graph 0.2\n";
  if (rows.str().empty()) {
    gp << "unset logscale\nset label 'no pipeline with a finite, non-zero error' at graph 0.5,0.5 center\nplot [0:1][0:1] -1\n";
  } else {
    const std::string file = gp_string(scratch.write("pipelines.dat", rows.str()));
    gp << "plot " << file << " using 1:2 with points pt 7 ps 1.5 lc rgb '#1f77b4', \\\n     " << file
       << " using 1:($4 == 0 ? $2 : 1/0):3 with labels offset 1,0.8 left noenhanced, \\\n     " << file
       << " using 1:($4 == 1 ? $2 : 1/0):3 with labels offset 1,-0.8 left noenhanced\n";
  }
  run_gnuplot(scratch, gp.str(), png_path);
}

}  // namespace

void write_pipeline_report(const std::string& dir, const PipelineStudy& study) {
  fs::create_directories(dir);
  write_file_atomic((fs::path(dir) / "pipelines.csv").string(), pipelines_csv(study));
  write_file_atomic((fs::path(dir) / "pipelines.md").string(), pipelines_markdown(study));
  write_pipeline_plot((fs::path(dir) / "pipelines.png").string(), study);
}

}  // namespace sootfit::fit
