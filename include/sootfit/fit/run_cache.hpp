#pragma once
// The evaluation cache: every finished forward run of a fit, stored in the
// fit's folder under its key (forward_run.hpp: run_key), so that a fit run
// again after an interruption or a kill replays what it had reached.
//
// An entry is written to a temporary file and renamed into place, and holds
// its key and a SHA-256 checksum of its content: a crash leaves either no
// entry or a whole one, and an entry that does not check out (a foreign or
// damaged file) is ignored and replaced, never used.
#include <atomic>
#include <optional>
#include <string>

#include "sootfit/fit/forward_run.hpp"

namespace sootfit::fit {

class RunCache {
 public:
  explicit RunCache(std::string folder);
  const std::string& folder() const { return folder_; }

  // The stored outcome of the run with this key (marked from_cache), if any.
  std::optional<RunOutcome> find(const std::string& key) const;
  // Stores a finished run (Done or Unstable; others are not results and are
  // not stored). Throws std::runtime_error naming the file if it cannot write.
  void store(const std::string& key, const RunOutcome& outcome) const;

  std::string entry_path(const std::string& key) const;

 private:
  std::string folder_;
};

}  // namespace sootfit::fit
