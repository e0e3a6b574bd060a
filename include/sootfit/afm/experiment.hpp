#pragma once
// A simulated AFM experiment: the DEM simulation of a scene with its tip,
// protocol and cantilever, sampled into a force curve.
#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "sootfit/afm/quasi_static.hpp"
#include "sootfit/afm/scene.hpp"
#include "sootfit/dem/simulation.hpp"

namespace sootfit::afm {

struct CurveSample {
  double time_s;
  double tip_z_m;           // apex height
  double base_z_m;          // cantilever base (coupled mode; the apex path otherwise)
  double force_tip_N;       // g(t): z-force of the particles on the tip, positive = compression
  double force_apparent_N;  // what the instrument reports
  // The quasi-static protocol: relaxation steps to this equilibrium, whether
  // it was reached within max_relax_steps, and the snap it ends (0: none).
  std::uint64_t relax_steps = 0;
  bool relaxed = true;
  int event = 0;
};

// Where a quasi-static run stands (the approach with a trigger counts up to
// its limit, so the planned travel is an upper bound).
struct QuasiStaticProgress {
  double travelled_m;
  double planned_m;
  std::size_t equilibria;
  std::size_t snaps;
  std::uint64_t relax_steps;
  double wall_s;
};

struct RunOptions {
  // Called about every `progress_every_s` of wall time.
  std::function<void(std::uint64_t step, std::uint64_t total, double time_s, double wall_s)> progress;
  double progress_every_s = 2.0;
  std::function<void(const QuasiStaticProgress&)> quasi_static_progress;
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
  // The quasi-static protocol only.
  bool quasi_static = false;
  std::vector<SnapEvent> events;
  std::size_t unrelaxed_steps = 0;     // rows whose relaxation ran out of max_relax_steps
  // Relaxation steps in all (discarded trials too) and the particle-steps
  // integrated in them (fewer than steps times particles with the active set).
  std::uint64_t relaxation_steps = 0;
  std::uint64_t relaxation_particle_steps = 0;
  std::vector<std::string> warnings;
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
  ExperimentResult run_dynamic(const RunOptions& options);
  ExperimentResult run_quasi_static(const RunOptions& options);

  const Scene& scene_;
  std::unique_ptr<dem::Simulation> sim_;
  TipBody* tip_ = nullptr;  // owned by sim_
  std::optional<CantileverFilter> filter_;
  double apparent_ = 0.0;
};

}  // namespace sootfit::afm
