#pragma once
// One forward run of a fit as a self-contained request: the complete scene
// document and what reading it needs. Any process of the same program runs
// it to the same result (bit for bit), which makes runs movable between MPI
// ranks and storable in the evaluation cache (run_cache.hpp).
#include <atomic>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sootfit/afm/experiment.hpp"

namespace sootfit::fit {

struct RunRequest {
  std::string scene_path;               // relative file names in the document resolve against it
  std::string scene_text;               // the scene file's text (error messages quote its lines)
  std::string set_by;                   // "set by FIT.json": errors at set keys name the fit configuration
  nlohmann::json document;              // the scene, every override and parameter value applied
  std::vector<std::string> set_keys;
  bool time_axis = false;               // the curve is compared on time (a quasi-static scene cannot be)
  std::string fit_path, curve_file;     // for the error when it is
  std::string label;                    // what the run is, for messages ("point 3, curve 0, member 2")
};

enum class RunStatus : std::uint8_t { Done = 0, Unstable = 1, Interrupted = 2, BadInput = 3 };

// What a fit uses of a run: the curve, the quasi-static rows that did not
// relax, the neck breaks, the step count and the wall time it took.
struct RunOutcome {
  RunStatus status = RunStatus::Done;
  afm::ExperimentResult result;  // Done only
  std::string error_file, error_where, error_problem;  // Unstable (problem only) and BadInput
  bool from_cache = false;
  // Rethrows a BadInput as InputError and an Unstable as InstabilityError.
  void rethrow() const;
  void rethrow_bad_input() const;
};

// Reads the request's scene (checks that a fit can use it: a tip, and no
// quasi-static protocol for a curve on a time axis).
afm::Scene request_scene(const RunRequest& request);

// Runs a request; never throws for bad input or instability (the outcome
// says so), so that a remote rank can report either.
RunOutcome execute(const RunRequest& request, const std::atomic<bool>* stop);

std::string encode(const RunRequest& request);
RunRequest decode_request(const std::string& bytes);
std::string encode(const RunOutcome& outcome);
RunOutcome decode_outcome(const std::string& bytes);

// The identity of this build of the program: the SHA-256 of its executable
// file (computed once); any rebuild that changes the code changes it.
const std::string& program_identity();

// The cache key of a request: SHA-256 over the program identity, the scene
// path, the document (compact JSON, keys sorted) and the bytes of the
// aggregate file it names. The label and the error-message text are not part of it.
std::string run_key(const RunRequest& request);

}  // namespace sootfit::fit
