#include "sootfit/afm/deposition.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "sootfit/core/errors.hpp"
#include "sootfit/core/number_text.hpp"
#include "sootfit/dem/random.hpp"

namespace sootfit::afm {

namespace {

using dem::Vec3;

void check_options(const Scene& scene, const DepositionOptions& o) {
  check_deposition_options(o);
  if (!scene.dem.substrate)
    throw InputError(scene.path, "substrate", "deposition needs a substrate to land on: the scene has no \"substrate\" block");
  if (!scene.dem.substrate->contact)
    throw InputError(scene.path, "substrate.contact",
                     "deposition needs the substrate's contact (\"substrate.contact\"), or the aggregate falls through it");
  if (scene.dem.positions_m.empty()) throw InputError(scene.path, "aggregate", "the aggregate has no particles");
}

std::vector<dem::PairIndex> neck_pairs(const dem::Simulation& sim) {
  return sim.necks() ? sim.necks()->bonded_pairs() : std::vector<dem::PairIndex>{};
}

}  // namespace

void check_deposition_options(const DepositionOptions& o, const DepositionOptionNames& names) {
  const auto fail = [&](const std::string& member, const std::string& expected) {
    const auto name = names.names.find(member);
    throw InputError(names.where, name == names.names.end() ? member : name->second, expected);
  };
  if (!(o.speed_m_s >= 0.0) || !std::isfinite(o.speed_m_s))
    fail("speed_m_s", "expected a finite speed >= 0 m/s (downwards), got " + number_text(o.speed_m_s));
  if (!(o.start_gap_R >= 0.0) || !std::isfinite(o.start_gap_R))
    fail("start_gap_R", "expected a finite gap >= 0 in units of R, got " + number_text(o.start_gap_R));
  if (!(o.ke_per_particle_J > 0.0) || !std::isfinite(o.ke_per_particle_J))
    fail("ke_per_particle_J", "expected a positive, finite energy, got " + number_text(o.ke_per_particle_J));
  if (o.rest_steps < 1) fail("rest_steps", "expected at least 1 step");
  if (!(o.rest_displacement_m > 0.0) || !std::isfinite(o.rest_displacement_m))
    fail("rest_displacement_m", "expected a positive, finite length, got " + number_text(o.rest_displacement_m));
  if (!(o.max_time_s > 0.0) || !std::isfinite(o.max_time_s))
    fail("max_time_s", "expected a positive, finite time, got " + number_text(o.max_time_s));
  if (!std::isfinite(o.touching_gap_m)) fail("touching_gap_m", "expected a finite gap, got " + number_text(o.touching_gap_m));
  if (o.rotation_vector_rad && !o.rotation_vector_rad->allFinite())
    fail("rotation_vector_rad", "expected three finite numbers");
}

Eigen::Quaterniond random_rotation(std::uint64_t seed) {
  Random rng(seed);
  const double u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  const double t2 = 2.0 * std::numbers::pi * u2, t3 = 2.0 * std::numbers::pi * u3;
  // Eigen's constructor takes (w, x, y, z).
  return Eigen::Quaterniond(b * std::cos(t3), a * std::sin(t2), a * std::cos(t2), b * std::sin(t3)).normalized();
}

Eigen::Quaterniond rotation_from_vector(const Vec3& v) {
  const double angle = v.norm();
  if (!(angle > 0.0)) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, v / angle));
}

std::vector<Vec3> place_rigidly(const std::vector<Vec3>& x, const Eigen::Quaterniond& rotation, double z_bottom_m) {
  if (x.empty()) return {};
  Vec3 mean = Vec3::Zero();
  for (const Vec3& p : x) mean += p;
  mean /= static_cast<double>(x.size());
  const Eigen::Matrix3d r = rotation.normalized().toRotationMatrix();
  std::vector<Vec3> out;
  out.reserve(x.size());
  for (const Vec3& p : x) out.push_back(r * (p - mean));
  double z_min = out.front().z();
  for (const Vec3& p : out) z_min = std::min(z_min, p.z());
  for (Vec3& p : out) p.z() += z_bottom_m - z_min;
  return out;
}

RestingStats resting_stats(const std::vector<Vec3>& x, double radius_m, double substrate_z_m, double touching_gap_m) {
  RestingStats s;
  if (x.empty()) return s;
  s.lowest_center_z_m = s.highest_center_z_m = x.front().z();
  for (const Vec3& p : x) {
    s.lowest_center_z_m = std::min(s.lowest_center_z_m, p.z());
    s.highest_center_z_m = std::max(s.highest_center_z_m, p.z());
    if (p.z() - radius_m - substrate_z_m < touching_gap_m) ++s.touching;
  }
  return s;
}

DepositionResult deposit(const Scene& scene, const DepositionOptions& o) {
  check_options(scene, o);
  const auto wall_start = std::chrono::steady_clock::now();
  const auto wall = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count(); };

  DepositionResult result;
  const double R = scene.dem.particles.radius_m;
  const double z_sub = scene.dem.substrate->z_m;
  const std::size_t n = scene.dem.positions_m.size();
  result.substrate_z_m = z_sub;
  result.start_gap_m = o.start_gap_R * R;
  result.rotation = o.rotation_vector_rad ? rotation_from_vector(*o.rotation_vector_rad) : random_rotation(o.rotation_seed);

  dem::SimulationSpec spec = scene.dem;
  spec.other_surfaces.clear();  // the tip is not part of a deposition
  spec.positions_m = place_rigidly(scene.dem.positions_m, result.rotation, z_sub + R + result.start_gap_m);
  spec.velocities_m_s.assign(n, Vec3(0.0, 0.0, -o.speed_m_s));
  spec.angular_velocities_rad_s.assign(n, Vec3::Zero());
  result.start_positions_m = spec.positions_m;

  result.simulation = std::make_unique<dem::Simulation>(spec);
  dem::Simulation& sim = *result.simulation;
  result.dt_s = sim.dt_s();
  result.initial_necks = neck_pairs(sim);
  const double max_steps = std::ceil(o.max_time_s / result.dt_s);
  if (!(max_steps < 1.8e19))  // beyond 64 bits the conversion would be undefined
    throw std::invalid_argument("deposit: the time limit " + number_text(o.max_time_s) + " s is too many steps of " +
                                number_text(result.dt_s) + " s");
  result.max_steps = static_cast<std::uint64_t>(max_steps);

  const double mass = spec.particles.mass_kg();
  const double inertia = spec.particles.inertia_kg_m2();
  const double ke_limit = o.ke_per_particle_J * static_cast<double>(n);
  const double touch_z = z_sub + R + o.touching_gap_m;  // a centre below this touches
  const double max_move2 = o.rest_displacement_m * o.rest_displacement_m;
  const auto& state = sim.state();
  std::vector<Vec3> anchor;  // positions at the first quiet step of the current window
  std::uint64_t quiet = 0;
  double ke = 0.0;
  double next_progress = o.progress_interval_s;
  while (sim.steps_done() < result.max_steps) {
    if (o.stop && o.stop->load()) {
      result.interrupted = true;
      break;
    }
    sim.step();
    ke = 0.0;
    bool on_substrate = false;
    for (std::size_t i = 0; i < n; ++i) {
      ke += mass * state.v[i].squaredNorm() + inertia * state.w[i].squaredNorm();
      on_substrate = on_substrate || state.x[i].z() < touch_z;
    }
    ke *= 0.5;
    if (ke < ke_limit && on_substrate) {
      if (quiet == 0) {
        anchor = state.x;
      } else {
        bool still = true;
        for (std::size_t i = 0; i < n && still; ++i) still = (state.x[i] - anchor[i]).squaredNorm() <= max_move2;
        if (!still) {  // moved too far: a new window starts here
          anchor = state.x;
          quiet = 0;
        }
      }
      ++quiet;
    } else {
      quiet = 0;
    }
    if (quiet >= o.rest_steps) {
      result.came_to_rest = true;
      break;
    }
    if (o.progress && (sim.steps_done() & 1023) == 0) {
      const double w = wall();
      if (w >= next_progress) {
        o.progress({sim.steps_done(), result.max_steps, sim.time_s(), w, ke / static_cast<double>(n), quiet});
        next_progress = w + o.progress_interval_s;
      }
    }
  }
  if (sim.steps_done() == 0) ke = sim.kinetic_energy_J();

  result.positions_m = state.x;
  result.intact_necks = neck_pairs(sim);
  result.resting = resting_stats(result.positions_m, R, z_sub, o.touching_gap_m);
  result.steps = sim.steps_done();
  result.time_s = sim.time_s();
  result.final_ke_per_particle_J = ke / static_cast<double>(n);
  result.wall_s = wall();
  return result;
}

}  // namespace sootfit::afm
