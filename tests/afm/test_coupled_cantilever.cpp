// Coupled cantilever mode against a compliant obstacle (issue 3).
#include <gtest/gtest.h>

#include <cmath>

#include "sootfit/afm/experiment.hpp"

using namespace sootfit;
using afm::Vec3;

namespace {

constexpr double R = 14e-9;

dem::ContactParams normal_only(double k, double gamma) {
  dem::ContactParams c;
  c.k_n = k;
  c.gamma_n = gamma;
  return c;
}

// A particle resting on the substrate, pressed by a sphere tip hanging on a
// cantilever spring k_c from a base moving down at 1 cm/s. No Hamaker. The
// obstacle is the tip-particle and particle-substrate contacts in series.
afm::Scene pressed_particle(double k_contact, double k_c) {
  afm::Scene scene;
  scene.dem.particles = {R, 1700.0};
  scene.dem.positions_m = {Vec3(0, 0, R)};
  const double gamma = 2e-10;  // about half-critical for the particle on its contacts
  scene.dem.substrate = dem::SubstrateParams{0.0, normal_only(k_contact, gamma), std::nullopt};
  afm::TipParams tip;
  tip.geometry = afm::TipGeometry::sphere(20e-9);
  tip.contact = normal_only(k_contact, gamma);
  scene.tip = tip;
  const double start = 2 * R + 0.5e-9;
  scene.protocol.emplace(start, afm::LinearProfile{0.01, 2 * R - 2e-9, 0.0, 0.01, start});
  scene.probe_particle = 0;
  scene.cantilever.mode = afm::CantileverMode::Coupled;
  scene.cantilever.params = {2 * M_PI * 70e6, 1.0};
  scene.cantilever.k_c_N_m = k_c;
  scene.dem.other_surfaces.push_back({"tip", *tip.contact, k_c / std::pow(scene.cantilever.params.omega0_rad_s, 2)});
  scene.dem.dt_s = 1e-11;
  scene.steps = static_cast<std::uint64_t>((0.5e-9 + 2e-9) / 0.01 / scene.dem.dt_s);
  scene.output.sample_every_steps = 10;
  return scene;
}

// Slope of apparent force against base height by least squares over the
// samples with force between 20 % and 90 % of the maximum.
double compression_slope(const std::vector<afm::CurveSample>& curve) {
  double f_max = 0;
  for (const auto& s : curve) f_max = std::max(f_max, s.force_apparent_N);
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (const auto& s : curve) {
    if (s.force_apparent_N < 0.2 * f_max || s.force_apparent_N > 0.9 * f_max) continue;
    const double x = -s.base_z_m;  // base displacement, positive downwards
    sx += x, sy += s.force_apparent_N, sxx += x * x, sxy += x * s.force_apparent_N, ++n;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

}  // namespace

// Against an obstacle of stiffness k_s the apparent force rises with base
// displacement at k_c k_s / (k_c + k_s) (springs in series), within 1 %.
// Here k_s = k/2 (two contacts of stiffness k in series).
TEST(CoupledCantilever, SlopeAgainstObstacleIsSeriesStiffness) {
  for (auto [k_contact, k_c] : {std::pair{2.0, 1.0}, std::pair{2.0, 0.1}, std::pair{0.2, 1.0}}) {
    const afm::Scene scene = pressed_particle(k_contact, k_c);
    afm::Experiment experiment(scene);
    const afm::ExperimentResult result = experiment.run();
    const double k_s = k_contact / 2;
    const double expected = k_c * k_s / (k_c + k_s);
    EXPECT_NEAR(compression_slope(result.curve) / expected, 1.0, 0.01) << "k = " << k_contact << ", k_c = " << k_c;
    // the tip sits at base + deflection
    const afm::CurveSample& last = result.curve.back();
    EXPECT_NEAR(last.tip_z_m - last.base_z_m, last.force_apparent_N / k_c, 1e-18);
  }
}
