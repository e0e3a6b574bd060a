#pragma once
// Synthetic recovery: if the truth were these parameters, would this fit
// configuration recover them, how precisely, and at what cost? Simulate at
// the truth, add noise, fit from the configured start, over several noise
// seeds (fitting.md, "Synthetic recovery protocol").
#include <atomic>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sootfit/fit/fit_config.hpp"
#include "sootfit/fit/fit_result.hpp"

namespace sootfit::fit {

struct RecoveryOptions {
  std::map<std::string, double> truth;  // parameter name -> true value (default: the scene's value)
  double noise_N = 0.0;                 // Gaussian noise added to the synthetic curves
  int seeds = 10;                       // noise seeds 1..seeds
  double finer_dt_factor = 1.0;         // > 1: data made with dt / factor (model mismatch)
  std::string work_dir;                 // synthetic curves are written here
  std::string cache_folder;             // evaluation caches, one per seed's fit in seed<N>/ (empty: none)
  int threads = 0;
  const std::atomic<bool>* stop = nullptr;
  std::function<void(const std::string&)> log;
};

struct ParameterRecovery {
  std::string name;
  double truth = kUnknown;
  double mean_fitted = kUnknown;
  double bias = kUnknown;            // mean fitted - truth
  double relative_error = kUnknown;  // mean over seeds of |fitted - truth| / |truth|
  double mean_stderr = kUnknown;
  double coverage = kUnknown;        // fraction of seeds whose 95 % interval holds the truth
  int not_identifiable = 0;          // seeds in which the fit called it not identifiable
  std::vector<double> fitted;        // per seed
};

struct RecoveryResult {
  std::string config;
  double noise_N = 0.0;
  double finer_dt_factor = 1.0;
  int seeds = 0;
  std::vector<ParameterRecovery> parameters;
  std::vector<long> evaluations;      // per fit
  std::vector<double> wall_seconds;   // per fit
  std::vector<std::string> warnings;
  bool complete = true;
};

RecoveryResult run_recovery(const FitConfig& config, const RecoveryOptions& options);

nlohmann::json recovery_json(const RecoveryResult& result);
std::string recovery_markdown(const RecoveryResult& result);
// Writes recovery.json and recovery.md into dir as one set: both under
// temporary names first, then renamed, recovery.md last.
void write_recovery_report(const std::string& dir, const RecoveryResult& result);

}  // namespace sootfit::fit
