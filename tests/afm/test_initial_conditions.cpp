// Per-particle initial velocities and spins from the xyz columns, in motion
// (suite InitialConditions). A lone particle with no forces (no contact,
// substrate or tip) moves at its velocity: after 1000 steps of dt its centre
// is x0 + v 1000 dt (velocity Verlet is exact without forces, so to rounding),
// and its spin of 1e9 rad/s about z stays (no torque acts).
#include <filesystem>

#include <Eigen/Core>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sootfit/afm/experiment.hpp"
#include "sootfit/io/scene_reader.hpp"
#include "../support/scratch.hpp"

namespace {

constexpr double kR = 1.4e-8;  // m

TEST(InitialConditions, ALoneParticleKeepsItsVelocityAndSpin) {
  const sootfit::test::ScratchDir scratch("initial_conditions");
  sootfit::test::write_text(scratch.path() / "moving.xyz",
                            "x,y,z,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s\n0,0,1,2.5,0,-1,0,0,1e9\n");
  const nlohmann::json scene = {{"particles", {{"radius_m", kR}, {"density_kg_m3", 1700.0}}},
                                {"aggregate", {{"file", "moving.xyz"}, {"format", "xyz"}, {"length_unit_m", kR}}},
                                {"time", {{"steps", 1000}, {"dt_s", 1e-13}}}};
  sootfit::test::write_text(scratch.path() / "scene.json", scene.dump(2));
  const sootfit::afm::Scene s = sootfit::io::read_scene((scratch.path() / "scene.json").string());
  sootfit::afm::Experiment experiment(s);
  experiment.run();
  const auto& state = experiment.simulation().state();
  const double t = 1000 * 1e-13;
  EXPECT_NEAR(state.x[0].x(), 2.5 * t, 1e-12 * 2.5 * t);
  EXPECT_NEAR(state.x[0].z(), kR - 1.0 * t, 1e-12 * kR);
  EXPECT_EQ(state.w[0], Eigen::Vector3d(0.0, 0.0, 1e9));
}

}  // namespace
