#pragma once
// Particle properties and the state of N spheres (structure of arrays).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <numbers>
#include <vector>

namespace sootfit::dem {

using Vec3 = Eigen::Vector3d;

// All particles of an aggregate share one radius and density.
struct ParticleProperties {
  double radius_m = 14e-9;
  double density_kg_m3 = 1700.0;

  double mass_kg() const {
    return 4.0 / 3.0 * std::numbers::pi * radius_m * radius_m * radius_m * density_kg_m3;
  }
  // Moment of inertia of a solid sphere, 2/5 m R^2.
  double inertia_kg_m2() const { return 0.4 * mass_kg() * radius_m * radius_m; }
};

// State of N spheres. Forces and torques are the ones acting at the current
// positions; orientation is integrated only when an interaction needs it.
struct ParticleState {
  std::vector<Vec3> x;    // position, m
  std::vector<Vec3> v;    // velocity, m/s
  std::vector<Vec3> w;    // angular velocity, rad/s
  std::vector<Eigen::Quaterniond> q;  // orientation (body to world)
  std::vector<Vec3> f;    // force, N
  std::vector<Vec3> tau;  // torque, N m

  ParticleState() = default;
  explicit ParticleState(std::vector<Vec3> positions)
      : x(std::move(positions)),
        v(x.size(), Vec3::Zero()),
        w(x.size(), Vec3::Zero()),
        q(x.size(), Eigen::Quaterniond::Identity()),
        f(x.size(), Vec3::Zero()),
        tau(x.size(), Vec3::Zero()) {}

  std::size_t size() const { return x.size(); }
};

}  // namespace sootfit::dem
