#pragma once
// Small helpers shared by the studies (`sootfit study ...`): number text for
// the reports, the process's CPU time, one timed forward run, and a scene
// file read as a JSON document that a study edits before io::read_scene_json.
#include <time.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "sootfit/afm/experiment.hpp"
#include "sootfit/core/errors.hpp"

namespace sootfit::fit {

// %.<digits>g
inline std::string study_number(double v, int digits = 4) {
  std::ostringstream o;
  o << std::setprecision(digits) << v;
  return o.str();
}

// A fraction as a percentage with three significant digits, "n/a" when not finite.
inline std::string study_percent(double fraction) {
  return std::isfinite(fraction) ? study_number(100.0 * fraction, 3) + " %" : "n/a";
}

// CPU time of this process, s (the forward runs are single-threaded).
inline double process_cpu_seconds() {
  timespec t{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// One forward run, timed from building the experiment to its end (wall and
// CPU time); a run that goes unstable is kept as its message.
struct TimedRun {
  afm::ExperimentResult result;
  std::string failure;  // empty unless the run went unstable
  double wall_seconds = 0.0;
  double cpu_seconds = 0.0;
};

inline TimedRun timed_run(const afm::Scene& scene, const afm::RunOptions& options) {
  TimedRun r;
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = process_cpu_seconds();
  try {
    afm::Experiment experiment(scene);
    r.result = experiment.run(options);
  } catch (const InstabilityError& e) {
    r.failure = e.what();
  }
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.cpu_seconds = process_cpu_seconds() - cpu_start;
  return r;
}

// A scene file's text and its parsed document.
struct SceneDocument {
  std::string path;
  std::string text;
  nlohmann::json doc;
};

inline SceneDocument read_scene_document(const std::string& path) {
  SceneDocument d;
  d.path = path;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open the scene file");
  std::ostringstream text;
  text << in.rdbuf();
  d.text = text.str();
  try {
    d.doc = nlohmann::json::parse(d.text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path, "", std::string("not valid JSON: ") + e.what());
  }
  return d;
}

}  // namespace sootfit::fit
