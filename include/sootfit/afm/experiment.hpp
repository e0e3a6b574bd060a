#pragma once
// A simulated AFM experiment: the DEM simulation of a scene with its tip,
// protocol and cantilever, sampled into a force curve.
#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "sootfit/afm/scene.hpp"
#include "sootfit/dem/simulation.hpp"

namespace sootfit::afm {

struct CurveSample {
  double time_s;
  double tip_z_m;           // apex height
  double base_z_m;          // cantilever base (coupled mode; the apex path otherwise)
  double force_tip_N;       // g(t): z-force of the particles on the tip, positive = compression
  double force_apparent_N;  // what the instrument reports
};

struct RunOptions {
  // Called about every `progress_every_s` of wall time.
  std::function<void(std::uint64_t step, std::uint64_t total, double time_s, double wall_s)> progress;
  double progress_every_s = 2.0;
  // Called every scene.output.trajectory_every_steps steps (and at step 0).
  std::function<void(std::uint64_t step, const dem::Simulation&, const Vec3& tip_apex)> frame;
  // Set (e.g. by a signal handler) to stop early; the result is then incomplete.
  const std::atomic<bool>* stop = nullptr;
};

struct ExperimentResult {
  std::vector<CurveSample> curve;  // empty without a tip
  std::vector<dem::NeckBreak> breaks;
  std::uint64_t steps_done = 0;
  bool complete = true;
  double wall_seconds = 0.0;
};

class Experiment {
 public:
  // Throws InstabilityError for a given dt above the stability limit.
  explicit Experiment(const Scene& scene);
  ~Experiment();

  // Runs the scene's steps. An InstabilityError propagates with the partial
  // result lost; a stop request returns what was reached, marked incomplete.
  ExperimentResult run(const RunOptions& options = {});
  const dem::Simulation& simulation() const { return *sim_; }
  const TipBody* tip() const { return tip_; }

 private:
  CurveSample sample() const;

  const Scene& scene_;
  std::unique_ptr<dem::Simulation> sim_;
  TipBody* tip_ = nullptr;  // owned by sim_
  std::optional<CantileverFilter> filter_;
  double apparent_ = 0.0;
};

}  // namespace sootfit::afm
