// The prescribed tip path: the linear approach-dwell-retract profile and the
// published smooth reversal v(t) = -v + 2v (1/2 + 1/2 tanh(c (t - t_rev)))
// (physics.md section 6).
#include "sootfit/afm/protocol.hpp"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

namespace {

using sootfit::afm::LinearProfile;
using sootfit::afm::Protocol;
using sootfit::afm::SmoothReversalProfile;

// ---------------------------------------------------------------------------
// Linear profile: start 30 nm, approach at 2 m/s to 20 nm, dwell 5 ns,
// retract at 1 m/s to 50 nm.

constexpr double kZ0 = 30e-9;
constexpr double kApproach = 2.0;
constexpr double kTurn = 20e-9;
constexpr double kDwell = 5e-9;
constexpr double kRetract = 1.0;
constexpr double kFinal = 50e-9;
// By hand: approach 10 nm / 2 m/s = 5 ns; dwell 5 ns; retract 30 nm / 1 m/s = 30 ns.
constexpr double kTTurn = 5e-9;
constexpr double kTDwellEnd = 10e-9;
constexpr double kDuration = 40e-9;

Protocol linear() {
  LinearProfile p;
  p.approach_speed_m_s = kApproach;
  p.turnaround_z_m = kTurn;
  p.dwell_s = kDwell;
  p.retract_speed_m_s = kRetract;
  p.final_z_m = kFinal;
  return Protocol(kZ0, p);
}

TEST(Protocol, LinearDurationIsApproachPlusDwellPlusRetract) {
  const Protocol p = linear();
  EXPECT_NEAR(p.duration_s(), kDuration, 1e-22);
  EXPECT_EQ(p.start_z_m(), kZ0);
  EXPECT_EQ(p.approach_speed_m_s(), kApproach);
}

TEST(Protocol, LinearApproachPhase) {
  const Protocol p = linear();
  EXPECT_EQ(p.z(0.0), kZ0);
  for (const double t : {0.0, 1e-9, 2.5e-9, 4.9e-9}) {
    EXPECT_NEAR(p.z(t), kZ0 - kApproach * t, 1e-22) << "t = " << t;
    EXPECT_EQ(p.v(t), -kApproach) << "t = " << t;
  }
}

TEST(Protocol, LinearDwellPhase) {
  const Protocol p = linear();
  for (const double t : {5.1e-9, 7.5e-9, 9.9e-9}) {
    EXPECT_EQ(p.z(t), kTurn) << "t = " << t;
    EXPECT_EQ(p.v(t), 0.0) << "t = " << t;
  }
}

TEST(Protocol, LinearRetractPhase) {
  const Protocol p = linear();
  for (const double t : {10.1e-9, 20e-9, 39.9e-9}) {
    EXPECT_NEAR(p.z(t), kTurn + kRetract * (t - kTDwellEnd), 1e-22) << "t = " << t;
    EXPECT_EQ(p.v(t), kRetract) << "t = " << t;
  }
}

TEST(Protocol, LinearAfterTheEndStaysAtTheFinalHeight) {
  const Protocol p = linear();
  for (const double t : {40e-9, 41e-9, 1e-6}) {
    EXPECT_EQ(p.z(t), kFinal) << "t = " << t;
    EXPECT_EQ(p.v(t), 0.0) << "t = " << t;
  }
}

TEST(Protocol, LinearIsContinuousAtThePhaseBoundaries) {
  const Protocol p = linear();
  const double inf = std::numeric_limits<double>::infinity();
  for (const double t : {kTTurn, kTDwellEnd, p.duration_s()}) {
    const double before = p.z(std::nextafter(t, -inf));
    const double at = p.z(t);
    const double after = p.z(std::nextafter(t, inf));
    EXPECT_NEAR(before, at, 1e-20) << "t = " << t;
    EXPECT_NEAR(after, at, 1e-20) << "t = " << t;
  }
  EXPECT_NEAR(p.z(kTTurn), kTurn, 1e-22);
  EXPECT_NEAR(p.z(kTDwellEnd), kTurn, 1e-22);
  EXPECT_NEAR(p.z(p.duration_s()), kFinal, 1e-22);
}

TEST(Protocol, LinearWithoutDwellTurnsAtOnce) {
  LinearProfile lp{1.5, 10e-9, 0.0, 3.0, 10e-9 + 6e-9};
  const Protocol p(19e-9, lp);
  // 9 nm at 1.5 m/s = 6 ns, then 6 nm at 3 m/s = 2 ns.
  EXPECT_NEAR(p.duration_s(), 8e-9, 1e-22);
  EXPECT_NEAR(p.z(6e-9), 10e-9, 1e-22);
  EXPECT_EQ(p.v(5.9e-9), -1.5);
  EXPECT_EQ(p.v(6.1e-9), 3.0);  // no dwell: v jumps from -1.5 to +3 m/s
  EXPECT_NEAR(p.z(7e-9), 13e-9, 1e-22);
}

// ---------------------------------------------------------------------------
// Smooth reversal, with the published values: v = 1.5 m/s, c = 1e8 1/s,
// t_rev = 10.8 ns, 600 ns.

constexpr double kV = 1.5;
constexpr double kC = 1e8;
constexpr double kTRev = 10.8e-9;
constexpr double kStart = 30e-9;

Protocol smooth() { return Protocol(kStart, SmoothReversalProfile{kV, kTRev, kC, 600e-9}); }

// physics.md section 6, written as it stands there.
double published_v(double t) { return -kV + 2.0 * kV * (0.5 + 0.5 * std::tanh(kC * (t - kTRev))); }

TEST(Protocol, SmoothReversalVelocityIsThePublishedFormula) {
  const Protocol p = smooth();
  EXPECT_EQ(p.duration_s(), 600e-9);
  EXPECT_EQ(p.approach_speed_m_s(), kV);
  for (const double t : {0.0, 1e-9, 5e-9, 10e-9, 10.8e-9, 11.5e-9, 20e-9, 50e-9, 300e-9, 600e-9}) {
    EXPECT_NEAR(p.v(t), published_v(t), 1e-12 * kV) << "t = " << t;
  }
  // Values by hand: tanh(-1.08) = -0.793199..., so v(0) = -1.18980 m/s; v(t_rev) = 0;
  // long after the reversal the tip retracts at +v.
  EXPECT_NEAR(p.v(0.0), -1.5 * 0.793199, 1e-5);
  EXPECT_NEAR(p.v(kTRev), 0.0, 1e-15);
  EXPECT_NEAR(p.v(600e-9), kV, 1e-12);
}

TEST(Protocol, SmoothReversalStartsAtTheStartHeight) {
  const Protocol p = smooth();
  EXPECT_NEAR(p.z(0.0), kStart, 1e-24);
  EXPECT_EQ(p.start_z_m(), kStart);
}

TEST(Protocol, SmoothReversalPositionDerivativeIsTheVelocity) {
  const Protocol p = smooth();
  // Central difference with h = 1 ps: truncation error ~ (c h)^2 v / 6 ~ 1e-9 v,
  // round-off ~ 1e-23 m / 1e-12 s ~ 1e-11 m/s. Tolerance 1e-6 of the speed v
  // (relative to |v(t)| itself it would blow up at the reversal, where v(t) = 0).
  const double h = 1e-12;
  for (const double t : {1e-9, 5e-9, 10e-9, 10.5e-9, 11e-9, 12e-9, 20e-9, 40e-9, 100e-9, 599e-9}) {
    const double dzdt = (p.z(t + h) - p.z(t - h)) / (2.0 * h);
    EXPECT_NEAR(dzdt, p.v(t), 1e-6 * kV) << "t = " << t;
    if (std::abs(p.v(t)) > 0.1 * kV) EXPECT_NEAR(dzdt / p.v(t), 1.0, 1e-6) << "t = " << t;
  }
}

TEST(Protocol, SmoothReversalLowestPointIsAtTheReversal) {
  const Protocol p = smooth();
  // Depth below the start: the integral of v from 0 to t_rev, (v/c) ln cosh(c t_rev).
  const double depth = kV / kC * std::log(std::cosh(kC * kTRev));
  // For the published values: 15 nm x ln cosh(1.08) = 15 nm x 0.4960 = 7.440 nm.
  EXPECT_NEAR(depth, 7.440e-9, 0.001e-9);
  EXPECT_NEAR(kStart - p.z(kTRev), depth, 1e-18);

  // A scan over the run finds nothing lower than z(t_rev).
  double lowest = std::numeric_limits<double>::infinity();
  double t_lowest = -1.0;
  for (int k = 0; k <= 60000; ++k) {
    const double t = k * 1e-11;
    if (p.z(t) < lowest) {
      lowest = p.z(t);
      t_lowest = t;
    }
  }
  EXPECT_NEAR(t_lowest, kTRev, 1e-11);
  EXPECT_GE(lowest, p.z(kTRev) - 1e-22);
  EXPECT_GT(p.z(kTRev - 1e-9), p.z(kTRev));
  EXPECT_GT(p.z(kTRev + 1e-9), p.z(kTRev));
  // Symmetric about t_rev: z(t_rev - s) = z(t_rev + s).
  EXPECT_NEAR(p.z(kTRev - 5e-9), p.z(kTRev + 5e-9), 1e-20);
}

TEST(Protocol, SmoothReversalIsFiniteFarFromTheReversal) {
  // ln cosh of large arguments must not overflow: c t = 1e4 here.
  const Protocol p(kStart, SmoothReversalProfile{kV, kTRev, kC, 1e-4});
  const double t = 1e-4;
  ASSERT_TRUE(std::isfinite(p.z(t)));
  // Long after the reversal: z = start - depth + v (t - t_rev) - (v/c) ln 2, to round-off.
  const double depth = kV / kC * std::log(std::cosh(kC * kTRev));
  EXPECT_NEAR(p.z(t), kStart - depth + kV * (t - kTRev) - kV / kC * std::log(2.0), 1e-15);
}

}  // namespace
