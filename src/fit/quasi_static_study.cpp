// Checks b and c of the quasi-static protocol (quasi_static_study.hpp): the
// comparisons, the runs, and the report.
#include "sootfit/fit/quasi_static_study.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "sootfit/core/atomic_file.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/dem/time_step.hpp"
#include "sootfit/fit/forward_model.hpp"
#include "sootfit/fit/study_support.hpp"
#include "sootfit/io/scene_reader.hpp"

namespace sootfit::fit {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

std::string num(double v, int digits = 4) { return study_number(v, digits); }
std::string percent(double fraction) { return study_percent(fraction); }

// ---------------------------------------------------------------- branches

// One leg of a curve on the path coordinate s = dir * base_z, which grows
// along the path (dir = -1 on the approach, +1 on the retraction).
struct Branch {
  double dir = 1.0;
  std::size_t first_row = 0;     // curve row of the branch's first point
  std::vector<double> s, force;  // s non-decreasing
};

struct Branches {
  Branch approach, retract;
  std::size_t turn_first = 0, turn_last = 0;  // rows at the lowest base height
};

Branches branches_of(const std::vector<afm::CurveSample>& curve) {
  Branches b;
  if (curve.empty()) return b;
  double lowest = curve.front().base_z_m;
  for (const afm::CurveSample& c : curve) lowest = std::min(lowest, c.base_z_m);
  const double tiny = 1e-15;
  std::size_t first = curve.size(), last = 0;
  for (std::size_t i = 0; i < curve.size(); ++i) {
    if (curve[i].base_z_m <= lowest + tiny) {
      first = std::min(first, i);
      last = i;
    }
  }
  b.turn_first = first;
  b.turn_last = last;
  b.approach.dir = -1.0;
  b.approach.first_row = 0;
  for (std::size_t i = 0; i <= first; ++i) {
    b.approach.s.push_back(-curve[i].base_z_m);
    b.approach.force.push_back(curve[i].force_apparent_N);
  }
  b.retract.dir = 1.0;
  b.retract.first_row = last;
  for (std::size_t i = last; i < curve.size(); ++i) {
    b.retract.s.push_back(curve[i].base_z_m);
    b.retract.force.push_back(curve[i].force_apparent_N);
  }
  return b;
}

double peak_of(const std::vector<afm::CurveSample>& curve) {
  double peak = 0.0;
  for (const afm::CurveSample& c : curve) peak = std::max(peak, std::abs(c.force_apparent_N));
  return peak;
}

// The branch an event's equilibrium after the snap lies on.
bool on_approach(const afm::SnapEvent& e, const Branches& b) { return e.row_after <= b.turn_first; }

// Where the dynamic branch crosses a snap that the quasi-static one makes
// between s_before and s_after: at its largest force step between two
// samples from s_before up to `until` (the next snap's start, or the end of
// the branch), or at s_after if that lies earlier. Near a fold the dynamics
// slow down, so the dynamic run jumps later than the quasi-static one; that
// lag vanishes as v -> 0, but more slowly than v.
double dynamic_snap_s(const Branch& db, double s_before, double s_after, double until) {
  double best_step = -1.0, at = s_after;
  for (std::size_t i = 1; i < db.s.size(); ++i) {
    if (db.s[i - 1] < s_before || db.s[i] > until) continue;
    const double step = std::abs(db.force[i] - db.force[i - 1]);
    if (step > best_step) {
      best_step = step;
      at = db.s[i];
    }
  }
  return std::max(at, s_after);
}

double rms(double sum_sq, std::size_t n) { return n > 0 ? std::sqrt(sum_sq / static_cast<double>(n)) : 0.0; }

}  // namespace

// ---------------------------------------------------------------- documents

json dynamic_document(const json& quasi_static_doc, double speed_m_s, std::uint64_t sample_every_steps, const std::string& file) {
  json d = quasi_static_doc;
  const json* p = io::find_dotted(d, "protocol");
  if (!p || !p->is_object()) throw InputError(file, "protocol", "expected the quasi-static protocol block");
  if (!p->contains("indentation_m")) {
    throw InputError(file, "protocol.indentation_m",
                     "the dynamic comparison needs the turnaround as indentation_m (a trigger force has no dynamic counterpart)");
  }
  json& protocol = d["protocol"];
  for (const char* key : {"step_m", "min_step_m", "max_step_m", "force_tolerance_N", "max_relax_steps", "approach_limit_m", "snap_dynamics_s",
                          "mass_scaling", "active_set"}) {
    protocol.erase(key);
  }
  protocol["profile"] = "linear";
  protocol["approach_speed_m_s"] = speed_m_s;
  protocol["retract_speed_m_s"] = speed_m_s;
  io::set_dotted(d, "output.sample_every_steps", sample_every_steps, file);
  return d;
}

json refined_document(const json& quasi_static_doc, const afm::QuasiStaticPath& path, const std::string& file) {
  json d = quasi_static_doc;
  io::set_dotted(d, "protocol.step_m", 0.5 * path.step_m, file);
  io::set_dotted(d, "protocol.force_tolerance_N", 0.5 * path.force_tolerance_N, file);
  io::set_dotted(d, "protocol.min_step_m", 0.5 * path.min_step_m, file);
  if (io::find_dotted(d, "protocol.max_step_m")) io::set_dotted(d, "protocol.max_step_m", 0.5 * path.max_step_m, file);
  return d;
}

std::uint64_t sample_every_for(double spacing_m, double speed_m_s, double dt_s) {
  const double n = std::floor(spacing_m / (speed_m_s * dt_s));
  return n < 1.0 ? 1 : static_cast<std::uint64_t>(n);
}

// ---------------------------------------------------------------- comparisons

DynamicComparison compare_dynamic(const afm::ExperimentResult& quasi_static, const afm::ExperimentResult& dynamic,
                                  double speed_m_s, double settle_s) {
  DynamicComparison c;
  c.peak_N = peak_of(quasi_static.curve);
  const Branches q = branches_of(quasi_static.curve), d = branches_of(dynamic.curve);
  const double window = speed_m_s * settle_s;
  auto one = [&](const Branch& qb, const Branch& db, bool approach, double& rms_out, double& rms_all_out) {
    // Settling windows on s: (start of the snap, its end + window], and a
    // window at each end of the branch: the tip's velocity jumps there (the
    // run starts, the tip turns, the run stops), and the dashpots pass the
    // jump on at once (gamma times the jump, then a ringing of a fixed time).
    std::vector<std::pair<double, double>> windows;
    if (!qb.s.empty()) {
      windows.emplace_back(qb.s.front() - 1.0, qb.s.front() + window);
      windows.emplace_back(qb.s.back() - window, qb.s.back() + 1.0);
    }
    std::vector<std::pair<double, double>> snaps;  // (s_before, s_after) of this branch's snaps, in order
    for (const afm::SnapEvent& e : quasi_static.events) {
      if (on_approach(e, q) != approach) continue;
      snaps.emplace_back(qb.dir * quasi_static.curve[e.row_before].base_z_m, qb.dir * e.base_z_m);
    }
    for (std::size_t k = 0; k < snaps.size(); ++k) {
      const double until = k + 1 < snaps.size() ? snaps[k + 1].first : (qb.s.empty() ? snaps[k].second : qb.s.back());
      const double s_dynamic = dynamic_snap_s(db, snaps[k].first, snaps[k].second, until);
      windows.emplace_back(snaps[k].first, s_dynamic + window);
    }
    double sum = 0.0, sum_all = 0.0;
    std::size_t n = 0, n_all = 0;
    for (std::size_t i = 0; i < qb.s.size(); ++i) {
      const double diff = interpolate(db.s, db.force, qb.s[i]) - qb.force[i];
      sum_all += diff * diff;
      ++n_all;
      const bool settling = std::any_of(windows.begin(), windows.end(), [&](const auto& w) {
        return qb.s[i] > w.first && qb.s[i] <= w.second;
      });
      if (settling) {
        ++c.rows_settling;
        continue;
      }
      sum += diff * diff;
      ++n;
      c.max_rel = std::max(c.max_rel, std::abs(diff));
    }
    c.rows += n_all;
    // A branch whose every row lies in a window (at high speed) tells nothing: unknown, not 0.
    rms_out = c.peak_N > 0 && n > 0 ? rms(sum, n) / c.peak_N : kUnknown;
    rms_all_out = c.peak_N > 0 ? rms(sum_all, n_all) / c.peak_N : kUnknown;
  };
  // The turnaround row belongs to both branches; on the retraction it is the one after the dwell.
  one(q.approach, d.approach, true, c.rms_approach_rel, c.rms_all_approach_rel);
  one(q.retract, d.retract, false, c.rms_retract_rel, c.rms_all_retract_rel);
  c.max_rel = c.peak_N > 0 ? c.max_rel / c.peak_N : kUnknown;
  return c;
}

RefinementComparison compare_refinement(const afm::ExperimentResult& coarse, const afm::ExperimentResult& fine,
                                        double coarse_step_m) {
  RefinementComparison c;
  c.peak_N = peak_of(coarse.curve);
  c.events_coarse = coarse.events.size();
  c.events_fine = fine.events.size();
  const Branches qc = branches_of(coarse.curve), qf = branches_of(fine.curve);
  auto one = [&](const Branch& bc, const Branch& bf, bool approach, double& sum) {
    std::vector<double> event_s;
    for (const afm::SnapEvent& e : coarse.events)
      if (on_approach(e, qc) == approach) event_s.push_back(bc.dir * e.base_z_m);
    for (const afm::SnapEvent& e : fine.events)
      if (on_approach(e, qf) == approach) event_s.push_back(bf.dir * e.base_z_m);
    for (std::size_t i = 0; i < bc.s.size(); ++i) {
      ++c.rows;
      const bool near = std::any_of(event_s.begin(), event_s.end(),
                                    [&](double s) { return std::abs(bc.s[i] - s) <= coarse_step_m * (1 + 1e-9); });
      if (near) {
        ++c.rows_near_events;
        continue;
      }
      const double diff = interpolate(bf.s, bf.force, bc.s[i]) - bc.force[i];
      sum += diff * diff;
      c.max_away_rel = std::max(c.max_away_rel, std::abs(diff));
    }
  };
  double sum = 0.0;
  one(qc.approach, qf.approach, true, sum);
  one(qc.retract, qf.retract, false, sum);
  c.rms_away_rel = c.peak_N > 0 ? rms(sum, c.rows - c.rows_near_events) / c.peak_N : kUnknown;
  c.max_away_rel = c.peak_N > 0 ? c.max_away_rel / c.peak_N : kUnknown;
  // Events: the k-th coarse event of a kind on a branch against the k-th fine one.
  std::vector<bool> used(fine.events.size(), false);
  for (const afm::SnapEvent& e : coarse.events) {
    const bool approach = on_approach(e, qc);
    for (std::size_t j = 0; j < fine.events.size(); ++j) {
      const afm::SnapEvent& f = fine.events[j];
      if (used[j] || f.kind != e.kind || on_approach(f, qf) != approach) continue;
      used[j] = true;
      ++c.events_matched;
      c.max_event_shift_m = std::max(c.max_event_shift_m, std::abs(f.base_z_m - e.base_z_m));
      break;
    }
  }
  c.max_event_shift_steps = c.max_event_shift_m / coarse_step_m;
  return c;
}

// ---------------------------------------------------------------- runs

namespace {

struct Outcome {
  afm::ExperimentResult result;
  QuasiStaticRunInfo info;
};

Outcome run_scene(const afm::Scene& scene, const std::string& label, const QuasiStaticStudyOptions& o) {
  afm::RunOptions options;
  options.stop = o.stop;
  options.progress_every_s = 10.0;
  if (o.log) {
    options.progress = [&](std::uint64_t step, std::uint64_t total, double, double wall) {
      o.log("  " + label + ": step " + std::to_string(step) + " of " + std::to_string(total) + ", " + num(wall, 3) + " s");
    };
    options.quasi_static_progress = [&](const afm::QuasiStaticProgress& p) {
      o.log("  " + label + ": " + num(p.travelled_m) + " of " + num(p.planned_m) + " m, " + std::to_string(p.equilibria) +
            " equilibria, " + std::to_string(p.snaps) + " snaps, " + num(p.wall_s, 3) + " s");
    };
  }
  TimedRun t = timed_run(scene, options);
  Outcome out;
  out.result = std::move(t.result);
  out.info.label = label;
  out.info.failure = t.failure;
  out.info.wall_seconds = t.wall_seconds;
  out.info.cpu_seconds = t.cpu_seconds;
  out.info.steps = out.result.steps_done;
  out.info.rows = out.result.curve.size();
  out.info.unrelaxed = out.result.unrelaxed_steps;
  return out;
}

std::string info_line(const std::string& scene, const QuasiStaticRunInfo& i) {
  std::string line = scene + ", " + i.label + ": " + std::to_string(i.rows) + " rows, " + std::to_string(i.steps) + " steps, " +
                     num(i.wall_seconds, 3) + " s";
  if (i.unrelaxed > 0) line += ", " + std::to_string(i.unrelaxed) + " rows not relaxed";
  return i.failure.empty() ? line : line + ", FAILED: " + i.failure;
}

bool stopped(const QuasiStaticStudyOptions& o) { return o.stop && o.stop->load(); }

std::string event_text(const afm::SnapEvent& e, bool approach) {
  return e.kind + " at " + num(e.base_z_m * 1e9, 6) + " nm (" + (approach ? "approach" : "retract") + ", " +
         num(e.force_apparent_before_N, 3) + " -> " + num(e.force_apparent_after_N, 3) + " N)";
}

// One scene: the quasi-static run, the dynamic runs, the refined run. False when interrupted.
bool study_scene(const std::string& path, const QuasiStaticStudyOptions& o, QuasiStaticStudy& study) {
  const SceneDocument file = read_scene_document(path);
  const afm::Scene scene = io::read_scene_json(file.doc, path, file.text);
  if (!scene.quasi_static) throw InputError(path, "protocol.profile", "expected a quasi-static scene");
  SceneInfo info;
  info.name = fs::path(path).stem().string();
  info.path = path;
  info.dt_s = dem::time_step_of(scene.dem);
  const Outcome qs = run_scene(scene, "quasi-static", o);
  info.quasi_static = qs.info;
  info.peak_N = peak_of(qs.result.curve);
  const Branches b = branches_of(qs.result.curve);
  for (const afm::SnapEvent& e : qs.result.events) info.events.push_back(event_text(e, on_approach(e, b)));
  if (o.log) o.log(info_line(info.name, qs.info));
  study.scenes.push_back(info);
  if (!qs.result.complete || !qs.info.failure.empty()) return qs.result.complete;

  const afm::QuasiStaticPath& path_qs = *scene.quasi_static;
  for (double v : o.speeds_m_s) {
    if (stopped(o)) return false;
    const std::uint64_t every = sample_every_for(o.sample_spacing_fraction * path_qs.min_step_m, v, info.dt_s);
    const json doc = dynamic_document(file.doc, v, every, path);
    const afm::Scene dyn_scene = io::read_scene_json(doc, path, file.text);
    DynamicRow row;
    row.scene = info.name;
    row.speed_m_s = v;
    const Outcome dyn = run_scene(dyn_scene, "v = " + num(v) + " m/s", o);
    row.run = dyn.info;
    if (!dyn.result.complete) return false;
    if (dyn.info.failure.empty()) {
      row.comparison = compare_dynamic(qs.result, dyn.result, v, o.settle_s);
    } else {
      row.comparison.rms_approach_rel = row.comparison.rms_retract_rel = kUnknown;
    }
    if (o.log) {
      o.log(info_line(info.name, dyn.info) + ", RMS approach " + percent(row.comparison.rms_approach_rel) + ", retract " +
            percent(row.comparison.rms_retract_rel) + " (every row: " + percent(row.comparison.rms_all_approach_rel) + ", " +
            percent(row.comparison.rms_all_retract_rel) + ")");
    }
    study.dynamic_rows.push_back(row);
  }

  if (stopped(o)) return false;
  const json fine_doc = refined_document(file.doc, path_qs, path);
  const afm::Scene fine_scene = io::read_scene_json(fine_doc, path, file.text);
  const Outcome fine = run_scene(fine_scene, "half step and tolerance", o);
  if (!fine.result.complete) return false;
  RefinementRow r;
  r.scene = info.name;
  r.step_m = path_qs.step_m;
  r.force_tolerance_N = path_qs.force_tolerance_N;
  r.min_step_m = path_qs.min_step_m;
  r.coarse = qs.info;
  r.fine = fine.info;
  if (fine.info.failure.empty()) r.comparison = compare_refinement(qs.result, fine.result, path_qs.step_m);
  if (o.log) {
    o.log(info_line(info.name, fine.info) + ", RMS change away from events " + percent(r.comparison.rms_away_rel) +
          ", largest event shift " + num(r.comparison.max_event_shift_steps, 3) + " steps, events " +
          std::to_string(r.comparison.events_matched) + " matched of " + std::to_string(r.comparison.events_coarse) + "/" +
          std::to_string(r.comparison.events_fine));
  }
  study.refinement_rows.push_back(r);
  return true;
}

}  // namespace

QuasiStaticStudy run_quasi_static_study(const QuasiStaticStudyOptions& options) {
  const auto start = Clock::now();
  QuasiStaticStudy study;
  study.options = options;
  for (double v : options.speeds_m_s)
    if (!(v > 0)) throw InputError("command line", "speed " + num(v), "expected a tip speed > 0 m/s");
  for (const std::string& path : options.scenes) {
    if (stopped(options) || !study_scene(path, options, study)) {
      study.complete = false;
      break;
    }
  }
  study.wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return study;
}

bool check_b_passes(const QuasiStaticStudy& study, const std::string& scene) {
  std::vector<const DynamicRow*> rows;
  for (const DynamicRow& r : study.dynamic_rows)
    if (r.scene == scene) rows.push_back(&r);
  if (rows.empty()) return false;
  std::sort(rows.begin(), rows.end(), [](const DynamicRow* a, const DynamicRow* b) { return a->speed_m_s > b->speed_m_s; });
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const double e = rows[k]->comparison.worst_rel();
    if (!std::isfinite(e)) return false;
    if (k > 0 && e >= rows[k - 1]->comparison.worst_rel()) return false;
  }
  return rows.back()->comparison.worst_rel() < study.options.tolerance_b;
}

bool check_c_passes(const QuasiStaticStudy& study, const std::string& scene) {
  for (const RefinementRow& r : study.refinement_rows) {
    if (r.scene != scene) continue;
    const RefinementComparison& c = r.comparison;
    return r.fine.failure.empty() && c.rms_away_rel < study.options.tolerance_c && c.events_matched == c.events_coarse &&
           c.events_coarse == c.events_fine && c.max_event_shift_steps < study.options.shift_tolerance_steps;
  }
  return false;
}

// ---------------------------------------------------------------- report

std::string quasi_static_study_csv(const QuasiStaticStudy& study) {
  std::ostringstream o;
  o << std::setprecision(6);
  o << "check,scene,speed_m_s,step_m,force_tolerance_N,rms_approach_rel,rms_retract_rel,rms_all_approach_rel,"
       "rms_all_retract_rel,rms_away_rel,max_away_rel,events_coarse,events_fine,events_matched,max_event_shift_steps,"
       "peak_force_N,rows,rows_left_out,steps,wall_seconds\n";
  for (const DynamicRow& r : study.dynamic_rows) {
    const DynamicComparison& c = r.comparison;
    o << "b," << r.scene << "," << r.speed_m_s << ",,," << c.rms_approach_rel << "," << c.rms_retract_rel << ","
      << c.rms_all_approach_rel << "," << c.rms_all_retract_rel << ",,,,,,," << c.peak_N << "," << c.rows << ","
      << c.rows_settling << "," << r.run.steps << "," << r.run.wall_seconds << "\n";
  }
  for (const RefinementRow& r : study.refinement_rows) {
    const RefinementComparison& c = r.comparison;
    o << "c," << r.scene << ",," << r.step_m << "," << r.force_tolerance_N << ",,,,," << c.rms_away_rel << ","
      << c.max_away_rel << "," << c.events_coarse << "," << c.events_fine << "," << c.events_matched << ","
      << c.max_event_shift_steps << "," << c.peak_N << "," << c.rows << "," << c.rows_near_events << ","
      << r.fine.steps << "," << r.fine.wall_seconds << "\n";
  }
  return o.str();
}

std::string quasi_static_study_markdown(const QuasiStaticStudy& study) {
  const QuasiStaticStudyOptions& opt = study.options;
  std::ostringstream o;
  o << "# The quasi-static protocol: validation checks b and c\n\n"
    << "Made by `" << opt.command << "` (" << num(study.wall_seconds, 3) << " s of wall time for the whole study).\n\n";
  if (!study.complete) o << "**INCOMPLETE: interrupted**\n\n";
  o << "## The scenes\n\n"
    << "| scene | dt (s) | quasi-static rows | relaxation steps | wall (s) | peak force (N) | snaps |\n|---|---|---|---|---|---|---|\n";
  for (const SceneInfo& s : study.scenes) {
    std::string events;
    for (const std::string& e : s.events) events += (events.empty() ? "" : "; ") + e;
    o << "| `" << s.path << "` | " << num(s.dt_s, 3) << " | " << s.quasi_static.rows
      << (s.quasi_static.unrelaxed ? " (" + std::to_string(s.quasi_static.unrelaxed) + " not relaxed)" : "") << " | "
      << s.quasi_static.steps << " | " << num(s.quasi_static.wall_seconds, 3) << " | " << num(s.peak_N, 3) << " | "
      << (events.empty() ? "none" : events) << " |\n";
  }
  o << "\n## Check b: dynamics converge to the quasi-static limit\n\n"
    << "Each scene is run again with `\"profile\": \"linear\"` at tip speed v (approach and retraction; the same start, "
       "turnaround, dwell and final height, and the same cantilever: with none, the base is the tip apex and the "
       "apparent force the tip force; in coupled mode the base moves and the tip hangs on the spring k_c, with the mass "
       "and damping of the scene's f0 and damping ratio, which the quasi-static run does not use). The dynamic apparent force is interpolated at the quasi-static rows on the base-height axis, approach and "
       "retract branches apart, and the RMS of (dynamic - quasi-static) is given as a fraction of the quasi-static peak "
       "|force|. Criterion: it falls as v falls, and is below "
    << percent(opt.tolerance_b) << " at the slowest speed (both branches).\n\n"
    << "What makes the comparison fair:\n\n"
    << "- The dynamic curve carries the dashpot forces gamma * (relative velocity), which scale with v; they are what "
       "this check expects to vanish as v -> 0, and they are counted.\n"
    << "- At a snap (a jump into contact, a neck rupture, a detachment) the dynamic curve is a transient: a particle in "
       "flight, then ringing on its contact springs (and a tip on its cantilever). It lasts a fixed time (these decay within nanoseconds), i.e. a base "
       "travel of v times that time, which vanishes as v -> 0. The quasi-static rows inside a settling window, from the "
       "equilibrium before each snap to v * "
    << num(opt.settle_s) << " s past the equilibrium after it or past the dynamic run's own jump, whichever comes "
       "later (its largest force step between two samples before the next snap: near a fold the dynamics slow down "
       "and jump later, a lag that vanishes as v -> 0 but more slowly than v), and within v * " << num(opt.settle_s)
    << " s of each end of a branch, are left out of the RMS; the column `every row` keeps them. Their number is "
       "`left out`. At the ends of the branches the tip's velocity jumps: the dynamic run starts (from the unrelaxed "
       "configuration, while the quasi-static run relaxes it first), the tip turns from -v to +v, and the run stops "
       "(its last sample is taken with the tip at rest). A dashpot passes such a jump on at once: a particle held by "
       "the tip feels gamma_n times the jump (on the dimer, 5e-9 kg/s x 0.03 m/s = 0.15 nN at the stop, 19 % of its "
       "peak, in the last row), then rings for a fixed time, like a snap.\n"
    << "- The dynamic curve is sampled every " << num(opt.sample_spacing_fraction) << " min_step_m of base travel, finer "
       "than the quasi-static rows, so its interpolation adds nothing measurable.\n\n"
    << "| scene | v (m/s) | RMS approach | RMS retract | every row: approach, retract | rows (left out) | max outside windows | dynamic steps | wall (s) | passes |\n"
    << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const DynamicRow& r : study.dynamic_rows) {
    const DynamicComparison& c = r.comparison;
    const bool last = &r == &study.dynamic_rows.back() || (&r + 1)->scene != r.scene;
    o << "| " << r.scene << " | " << num(r.speed_m_s) << " | " << percent(c.rms_approach_rel) << " | "
      << percent(c.rms_retract_rel) << " | " << percent(c.rms_all_approach_rel) << ", " << percent(c.rms_all_retract_rel)
      << " | " << c.rows << " (" << c.rows_settling << ") | " << percent(c.max_rel) << " | " << r.run.steps << " | "
      << num(r.run.wall_seconds, 3) << " | " << (last ? (check_b_passes(study, r.scene) ? "yes" : "**no**") : "") << " |\n";
  }
  o << "\n## Check c: the quasi-static curve converges numerically\n\n"
    << "Each scene at its step_m, force_tolerance_N and min_step_m, and at half of all three (max_step_m follows step_m "
       "unless the scene gives it, then it is halved too). The fine curve is interpolated at the coarse rows, branch by "
       "branch; rows within one coarse step of an event's base height (of either run) are left out. Criterion: the RMS "
       "change is below "
    << percent(opt.tolerance_c) << " of the coarse peak |force|, the events match (same kind, branch and order) and "
       "each moves by less than "
    << num(opt.shift_tolerance_steps) << " coarse step.\n\n"
    << "| scene | step_m (m) | force_tolerance_N (N) | min_step_m (m) | RMS change away from events | max change | rows (left out) | events coarse / fine / matched | largest event shift (coarse steps) | wall coarse, fine (s) | passes |\n"
    << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const RefinementRow& r : study.refinement_rows) {
    const RefinementComparison& c = r.comparison;
    o << "| " << r.scene << " | " << num(r.step_m) << " | " << num(r.force_tolerance_N) << " | " << num(r.min_step_m)
      << " | " << percent(c.rms_away_rel) << " | " << percent(c.max_away_rel) << " | " << c.rows << " ("
      << c.rows_near_events << ") | " << c.events_coarse << " / " << c.events_fine << " / " << c.events_matched << " | "
      << num(c.max_event_shift_steps, 3) << " (" << num(c.max_event_shift_m, 3) << " m) | " << num(r.coarse.wall_seconds, 3)
      << ", " << num(r.fine.wall_seconds, 3) << " | " << (check_c_passes(study, r.scene) ? "yes" : "**no**") << " |\n";
  }
  if (!study.notes.empty()) {
    o << "\n## Notes\n\n";
    for (const std::string& n : study.notes) o << "- " << n << "\n";
  }
  return o.str();
}

void write_quasi_static_study(const std::string& dir, const QuasiStaticStudy& study) {
  fs::create_directories(dir);
  write_file_atomic((fs::path(dir) / "study.csv").string(), quasi_static_study_csv(study));
  write_file_atomic((fs::path(dir) / "study.md").string(), quasi_static_study_markdown(study));
}

}  // namespace sootfit::fit
