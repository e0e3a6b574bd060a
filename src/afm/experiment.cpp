#include "sootfit/afm/experiment.hpp"

#include <chrono>

namespace sootfit::afm {

Experiment::Experiment(const Scene& scene) : scene_(scene), sim_(std::make_unique<dem::Simulation>(scene.dem)) {
  if (scene.tip && scene.protocol) {
    std::optional<CoupledCantilever> coupled;
    const CantileverSpec& c = scene.cantilever;
    if (c.mode == CantileverMode::Coupled && scene.quasi_static) {
      // Between equilibria only: the tip relaxes with the mass of one particle
      // and no damping of its own (the relaxation dissipates).
      coupled = CoupledCantilever{c.k_c_N_m, scene.dem.particles.mass_kg(), 0.0};
    } else if (c.mode == CantileverMode::Coupled) {
      const double w0 = c.params.omega0_rad_s;
      const double mass = c.k_c_N_m / (w0 * w0);
      coupled = CoupledCantilever{c.k_c_N_m, mass, 2.0 * c.params.damping_ratio * std::sqrt(c.k_c_N_m * mass)};
    }
    const Vec3& probe = scene.dem.positions_m[scene.probe_particle];
    auto tip = std::make_unique<TipBody>(*scene.tip, *scene.protocol, probe.x() + scene.tip_offset_x_m,
                                         probe.y() + scene.tip_offset_y_m, coupled,
                                         scene.dem.positions_m.size(), scene.dem.particles.radius_m);
    tip_ = tip.get();
    sim_->add_interaction(std::move(tip));
    if (c.mode == CantileverMode::Filter) {
      filter_.emplace(c.params, sim_->dt_s() * c.filter_every_steps);
      apparent_ = filter_->push(tip_->force_z_N());
    }
  }
}

Experiment::~Experiment() = default;

CurveSample Experiment::sample() const {
  CurveSample s{sim_->time_s(), tip_->apex().z(), tip_->base_z_m(), tip_->force_z_N(), 0.0};
  switch (scene_.cantilever.mode) {
    case CantileverMode::Filter: s.force_apparent_N = apparent_; break;
    case CantileverMode::Coupled: s.force_apparent_N = scene_.cantilever.k_c_N_m * tip_->deflection_m(); break;
    case CantileverMode::None: s.force_apparent_N = s.force_tip_N; break;
  }
  return s;
}

ExperimentResult Experiment::run(const RunOptions& options) {
  return scene_.quasi_static && tip_ ? run_quasi_static(options) : run_dynamic(options);
}

ExperimentResult Experiment::run_dynamic(const RunOptions& options) {
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  auto last_report = start;
  ExperimentResult result;
  const std::uint64_t total = scene_.steps;
  const std::uint64_t sample_every = scene_.output.sample_every_steps;
  const std::uint64_t frame_every = scene_.output.trajectory_every_steps;
  const std::uint64_t filter_every = static_cast<std::uint64_t>(scene_.cantilever.filter_every_steps);
  const Vec3 no_tip = Vec3::Zero();
  if (tip_) result.curve.reserve(total / sample_every + 2);

  for (std::uint64_t step = 0;; ++step) {
    if (tip_ && (step % sample_every == 0 || step == total)) result.curve.push_back(sample());
    if (options.frame && frame_every > 0 && step % frame_every == 0) options.frame(step, *sim_, tip_ ? tip_->apex() : no_tip);
    if (step == total) break;
    if (options.stop && options.stop->load(std::memory_order_relaxed)) {
      result.complete = false;
      break;
    }
    sim_->step();
    if (filter_ && (step + 1) % filter_every == 0) apparent_ = filter_->push(tip_->force_z_N());
    if (options.progress && (step & 1023) == 0) {
      const auto now = clock::now();
      if (std::chrono::duration<double>(now - last_report).count() >= options.progress_every_s) {
        last_report = now;
        options.progress(step + 1, total, sim_->time_s(), std::chrono::duration<double>(now - start).count());
      }
    }
  }
  result.steps_done = sim_->steps_done();
  result.breaks = sim_->breaks();
  result.wall_seconds = std::chrono::duration<double>(clock::now() - start).count();
  return result;
}

}  // namespace sootfit::afm
