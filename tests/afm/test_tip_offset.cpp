// An off-centre tip (protocol.offset_x_m): where it first touches the probe,
// and whether the sideways push makes the probe slide on the substrate.
// Scene: data/scenes/recovery_dimer.json reduced to one particle (R = 14 nm,
// centre at z = R) under a sphere tip (R_tip = 20 nm) with a weak Hamaker
// constant (1e-20 J) and a frictionless tip contact, offset d = 15 nm in x.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sootfit/afm/experiment.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/io/scene_reader.hpp"

namespace {

using sootfit::io::SceneOverride;

const std::string kScene = std::string(SOOTFIT_SOURCE_DIR) + "/data/scenes/recovery_dimer.json";
constexpr double kR = 1.4e-8;
constexpr double kTipR = 2e-8;
constexpr double kOffset = 1.5e-8;

sootfit::afm::Scene offcentre_scene(double substrate_mu) {
  std::vector<SceneOverride> set;
  for (const char* s : {"aggregate.file=../aggregates/single_particle.xyz", "protocol.probe_particle=0",
                        "hamaker.tip.A_J=1e-20", "tip.contact.normal.k_N_m=1", "tip.contact.normal.gamma_kg_s=1e-10",
                        "protocol.offset_x_m=1.5e-8", "protocol.approach_speed_m_s=1", "protocol.start_gap_m=2e-9",
                        "protocol.indentation_m=8e-9", "protocol.final_height_m=3e-8"}) {
    set.push_back(SceneOverride::parse(s));
  }
  set.push_back(SceneOverride::parse("substrate.contact.sliding.mu=" + std::to_string(substrate_mu)));
  return sootfit::io::read_scene(kScene, set);
}

TEST(TipOffset, FirstContactAtTheHeightGivenByTheOffset) {
  const sootfit::afm::Scene scene = offcentre_scene(1.0);
  sootfit::afm::Experiment experiment(scene);
  const auto result = experiment.run();
  // The spheres touch when their centres are R + R_tip apart:
  // apex height = R + sqrt((R + R_tip)^2 - d^2) - R_tip = 24.512 nm.
  const double expected_z = kR + std::sqrt((kR + kTipR) * (kR + kTipR) - kOffset * kOffset) - kTipR;
  double first_contact_z = 0.0;
  for (const auto& s : result.curve) {
    if (s.force_tip_N > 1e-11) {  // repulsion beyond the 1e-20 J attraction (a few pN)
      first_contact_z = s.tip_z_m;
      break;
    }
  }
  // One output sample is 100 steps of 1.6e-13 s at 1 m/s: 0.016 nm.
  EXPECT_NEAR(first_contact_z, expected_z, 5e-11);
}

TEST(TipOffset, ThePushSlidesTheProbeOnlyWhenFrictionIsLow) {
  // Sliding starts when F sin(theta) > mu (F cos(theta) + F_adh), theta = 26 deg
  // (sin = d / (R + R_tip)): tan(theta) = 0.49, so mu = 1 holds the probe and
  // mu = 0.1 lets it go. The tip at +x pushes the probe towards -x.
  for (const double mu : {0.1, 1.0}) {
    const sootfit::afm::Scene scene = offcentre_scene(mu);
    sootfit::afm::Experiment experiment(scene);
    experiment.run();
    const double x = experiment.simulation().state().x[0].x();
    if (mu < 0.5) {
      EXPECT_LT(x, -1e-9) << "mu = " << mu << ": the probe should have slid away from the tip";
    } else {
      EXPECT_NEAR(x, 0.0, 1e-11) << "mu = " << mu << ": the probe should stick (tangential spring only)";
    }
  }
}

TEST(TipOffset, AnOffsetBeyondOneMillimetreIsAnInputErrorNamingTheKey) {
  try {
    sootfit::io::read_scene(kScene, {SceneOverride::parse("protocol.offset_x_m=0.002")});
    FAIL() << "an offset of 2 mm was accepted";
  } catch (const sootfit::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("protocol.offset_x_m"), std::string::npos) << e.what();
  }
}

}  // namespace
