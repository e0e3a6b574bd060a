#pragma once
// A whole fit: the configured pipeline of optimiser stages from the start
// values, then the covariance at the best point, assembled into a FitResult.
#include <atomic>
#include <functional>
#include <string>

#include "sootfit/fit/fit_config.hpp"
#include "sootfit/fit/fit_result.hpp"

namespace sootfit::fit {

struct FitOptions {
  int threads = 0;                        // 0: the configuration's (or all cores)
  const std::atomic<bool>* stop = nullptr;  // set to stop early with the best point so far
  std::function<void(const std::string&)> log;  // progress lines
  std::string cache_folder;                     // the evaluation cache (run_cache.hpp); empty: none
};

FitResult run_fit(const FitConfig& config, const FitOptions& options = {});

}  // namespace sootfit::fit
