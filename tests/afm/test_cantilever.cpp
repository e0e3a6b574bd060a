// The cantilever filter against the analytic responses of
//   f''/w0^2 + (2 zeta/w0) f' + f = g.
// The filter is exact for piecewise-linear input, so every sample must match
// the continuous solution; tolerances are 1e-6 relative plus a 1e-9 absolute
// floor (relative to the response's scale) for values near zero.
#include "sootfit/afm/cantilever.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

namespace {

using sootfit::afm::CantileverFilter;
using sootfit::afm::CantileverParams;
using sootfit::afm::filter_series;

// A realistic cantilever: f0 = 300 kHz, so w0 ~ 1.9e6 rad/s.
const double kW0 = CantileverParams::from_frequency_hz(300e3).omega0_rad_s;
const double kStepsWH[] = {1e-4, 0.01, 1.0, 10.0, 100.0, 1e4};  // w0*h values tested

// Compares out[i] with exact(t_i), t_i = i h: |err| <= 1e-6 |exact| + 1e-9 scale.
// Reports only the first failing sample.
void expect_matches(const std::vector<double>& out, double h,
                    const std::function<double(double)>& exact, double scale) {
  for (std::size_t i = 0; i < out.size(); ++i) {
    const double t = static_cast<double>(i) * h, want = exact(t);
    const double tol = 1e-6 * std::abs(want) + 1e-9 * scale;
    if (!(std::abs(out[i] - want) <= tol)) {
      ADD_FAILURE() << "sample " << i << " (w0 t = " << kW0 * t << "): got " << out[i]
                    << ", want " << want << ", tol " << tol;
      return;
    }
  }
}

// Samples covering w0 t in [0, w0_t_end] at step w0*h (at least 50).
std::size_t samples(double wh, double w0_t_end) {
  return std::max<std::size_t>(50, static_cast<std::size_t>(std::ceil(w0_t_end / wh)) + 1);
}

// True unit step at t = 0 from rest: the first sample already holds 1 (see
// the header: the first sample only sets g_0), so the input is 1 on [0, h].
void check_step(double zeta, double w0_t_end, const std::function<double(double)>& exact) {
  for (double wh : kStepsWH) {
    SCOPED_TRACE("w0*h = " + std::to_string(wh));
    const double h = wh / kW0;
    const auto out = filter_series({kW0, zeta}, h, std::vector<double>(samples(wh, w0_t_end), 1.0));
    expect_matches(out, h, exact, 1.0);
    if (zeta > 0) {
      EXPECT_NEAR(out.back(), 1.0, 1e-9);  // steady state: DC gain 1
    }
  }
}

TEST(Cantilever, CriticalStepResponse) {
  // Expect 1 - e^{-w0 t}(w0 t + 1) at every sample; w0 t up to 40 leaves a
  // transient of 41 e^{-40} ~ 2e-16, so the last sample is 1 (DC gain).
  check_step(1.0, 40.0, [](double t) {
    const double x = kW0 * t;
    return 1.0 - std::exp(-x) * (x + 1.0);
  });
}

TEST(Cantilever, UnderdampedStepResponse) {
  // zeta = 0.1: expect 1 - e^{-zeta w0 t}(cos wd t + zeta/sqrt(1-zeta^2) sin wd t),
  // wd = w0 sqrt(1 - zeta^2); zeta w0 t up to 35 leaves e^{-35} ~ 6e-16.
  const double zeta = 0.1, s = std::sqrt(1.0 - zeta * zeta);
  check_step(zeta, 350.0, [=](double t) {
    const double x = kW0 * t;
    return 1.0 - std::exp(-zeta * x) * (std::cos(s * x) + zeta / s * std::sin(s * x));
  });
}

TEST(Cantilever, UndampedStepResponse) {
  // zeta = 0 (allowed): expect 1 - cos(w0 t), no decay, over ~16 periods
  // (at w0 h = 1e4 this checks the step matrices are an exact rotation).
  check_step(0.0, 100.0, [](double t) { return 1.0 - std::cos(kW0 * t); });
}

TEST(Cantilever, OverdampedStepResponse) {
  // zeta = 3: poles -p1, -p2 with p1,2 = w0 (zeta -/+ sqrt(zeta^2 - 1)); expect
  // 1 - (p2 e^{-p1 t} - p1 e^{-p2 t})/(p2 - p1) (zero value and slope at 0).
  // The slow pole p1 = 0.17 w0, so w0 t up to 210 leaves ~ e^{-36}.
  const double zeta = 3.0, r = std::sqrt(zeta * zeta - 1.0);
  const double p1 = kW0 * (zeta - r), p2 = kW0 * (zeta + r);
  check_step(zeta, 210.0, [=](double t) {
    return 1.0 - (p2 * std::exp(-p1 * t) - p1 * std::exp(-p2 * t)) / (p2 - p1);
  });
}

TEST(Cantilever, ImpulseResponse) {
  // A unit impulse enters f''/w0^2 = ... + delta(t), so right after it
  // f = 0, f' = w0^2. With zero input after, expect w0^2 t e^{-w0 t}
  // (peak w0/e, the scale of the absolute floor) at every sample.
  for (double wh : kStepsWH) {
    SCOPED_TRACE("w0*h = " + std::to_string(wh));
    const double h = wh / kW0;
    CantileverFilter filter({kW0, 1.0}, h);
    filter.reset(0.0, kW0 * kW0);
    std::vector<double> out(samples(wh, 40.0));
    for (double& o : out) o = filter.push(0.0);
    expect_matches(out, h, [](double t) { return kW0 * kW0 * t * std::exp(-kW0 * t); },
                   kW0 / std::exp(1.0));
  }
}

TEST(Cantilever, ImpulseResponseIntegratesToOneNotSlideForm) {
  // The DC gain w0^2/(s+w0)^2 at s = 0 is 1, so the response to a unit
  // impulse must integrate to 1. The seed slide printed w0^2 e^{-w0 t}
  // (missing the factor t): its integral is w0 (~1.9e6 here, and it even has
  // the wrong units), so it is not the impulse response. Trapezoid rule with
  // w0 h = 0.01 over w0 t in [0, 40]: quadrature error ~ (w0 h)^2/12 ~ 1e-5.
  const double wh = 0.01, h = wh / kW0;
  CantileverFilter filter({kW0, 1.0}, h);
  filter.reset(0.0, kW0 * kW0);
  double filt = 0.0, slide = 0.0;
  const std::size_t n = samples(wh, 40.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double w = (i == 0 || i + 1 == n) ? 0.5 * h : h;
    filt += w * filter.push(0.0);
    slide += w * kW0 * kW0 * std::exp(-kW0 * static_cast<double>(i) * h);
  }
  EXPECT_NEAR(filt, 1.0, 1e-4);         // expect 1: unit DC gain
  EXPECT_NEAR(slide / kW0, 1.0, 1e-4);  // the slide's form integrates to w0 ...
  EXPECT_GT(std::abs(slide - 1.0), 0.5);  // ... which is not 1
}

TEST(Cantilever, CriticalRampResponse) {
  // g = t is exactly piecewise linear, g_0 = 0, from rest. Laplace:
  // w0^2/(s^2 (s+w0)^2) = -2/(w0 s) + 1/s^2 + 2/(w0 (s+w0)) + 1/(s+w0)^2, so
  // expect t - 2/w0 + (2/w0 + t) e^{-w0 t} (0 at t = 0, lag 2/w0 later).
  for (double wh : kStepsWH) {
    SCOPED_TRACE("w0*h = " + std::to_string(wh));
    const double h = wh / kW0;
    std::vector<double> g(samples(wh, 40.0));
    for (std::size_t i = 0; i < g.size(); ++i) g[i] = static_cast<double>(i) * h;
    expect_matches(filter_series({kW0, 1.0}, h, g), h,
                   [](double t) { return t - 2.0 / kW0 + (2.0 / kW0 + t) * std::exp(-kW0 * t); },
                   1.0 / kW0);
  }
}

TEST(Cantilever, RampParticularSolutionAnyDamping) {
  // g = t has the particular solution f = t - 2 zeta/w0 (f'' = 0, f' = 1:
  // (2 zeta/w0) 1 + t - 2 zeta/w0 = t). Started on it (f = -2 zeta/w0,
  // f' = 1) there is no transient, so expect exactly t - 2 zeta/w0 at every
  // sample: this checks the ramp (first-order-hold) weights for every zeta.
  for (double zeta : {0.0, 0.1, 1.0, 3.0})
    for (double wh : kStepsWH) {
      SCOPED_TRACE("zeta = " + std::to_string(zeta) + ", w0*h = " + std::to_string(wh));
      const double h = wh / kW0, lag = 2.0 * zeta / kW0;
      CantileverFilter filter({kW0, zeta}, h);
      filter.reset(-lag, 1.0);
      std::vector<double> out(samples(wh, 40.0));
      for (std::size_t i = 0; i < out.size(); ++i) out[i] = filter.push(static_cast<double>(i) * h);
      expect_matches(out, h, [=](double t) { return t - lag; }, 1.0 / kW0);
    }
}

TEST(Cantilever, StableForLargeSteps) {
  // w0 h = 100 ... 1e6 with a random input bounded by 1: the output must be
  // finite and bounded by ~1 (for zeta >= 1 the hold-and-filter impulse
  // response is non-negative with unit area, so the bound is exactly 1; the
  // underdamped ringing excited by slope changes is ~ 2/(w0 h) here and
  // decays within the step). zeta = 0 is left out: an undamped oscillator is
  // only marginally stable (it keeps ringing from every kink of the input, so
  // no bound holds), and its exactness is checked by UndampedStepResponse.
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::vector<double> g(20000);
  for (double& x : g) x = uni(rng);
  for (double zeta : {0.1, 1.0, 3.0})
    for (double wh : {100.0, 1e4, 1e6}) {
      SCOPED_TRACE("zeta = " + std::to_string(zeta) + ", w0*h = " + std::to_string(wh));
      double peak = 0.0;
      for (double f : filter_series({kW0, zeta}, wh / kW0, g)) {
        ASSERT_TRUE(std::isfinite(f));
        peak = std::max(peak, std::abs(f));
      }
      EXPECT_LE(peak, zeta >= 1.0 ? 1.0 + 1e-12 : 1.1);
    }
}

TEST(Cantilever, FirstSampleOnlySetsInput) {
  // The first push returns the state set at t = 0 (0 from rest, 0.5 after
  // reset), whatever the input; filter_series equals streaming pushes.
  CantileverFilter filter({kW0, 1.0}, 1.0 / kW0);
  EXPECT_EQ(filter.push(7.0), 0.0);
  filter.reset(0.5, 0.0);
  EXPECT_EQ(filter.push(7.0), 0.5);
  const std::vector<double> g = {3.0, -1.0, 2.0, 2.0};
  const auto out = filter_series({kW0, 1.0}, 1.0 / kW0, g);
  CantileverFilter streaming({kW0, 1.0}, 1.0 / kW0);
  for (std::size_t i = 0; i < g.size(); ++i) EXPECT_EQ(out[i], streaming.push(g[i]));
}

TEST(Cantilever, InvalidParametersThrow) {
  const double inf = std::numeric_limits<double>::infinity(), nan = std::nan("");
  for (double w0 : {0.0, -1.0, nan, inf})
    EXPECT_THROW(CantileverFilter({w0, 1.0}, 1e-6), std::invalid_argument) << w0;
  for (double h : {0.0, -1e-6, nan, inf})
    EXPECT_THROW(CantileverFilter({kW0, 1.0}, h), std::invalid_argument) << h;
  for (double zeta : {-0.1, nan, inf})
    EXPECT_THROW(CantileverFilter({kW0, zeta}, 1e-6), std::invalid_argument) << zeta;
  EXPECT_THROW(CantileverFilter({1e300, 1.0}, 1e300), std::invalid_argument);  // w0 h overflows
  for (double q : {0.0, -5.0, nan})
    EXPECT_THROW(CantileverParams::from_quality_factor(kW0, q), std::invalid_argument) << q;
}

TEST(CantileverParams, Conversions) {
  // f0 = 1 kHz -> w0 = 2 pi 1000; Q = 5 -> zeta = 1/(2Q) = 0.1; and back.
  const auto p = CantileverParams::from_frequency_hz(1e3, 0.3);
  EXPECT_DOUBLE_EQ(p.omega0_rad_s, 2.0 * M_PI * 1e3);
  EXPECT_DOUBLE_EQ(p.damping_ratio, 0.3);
  EXPECT_DOUBLE_EQ(p.frequency_hz(), 1e3);
  const auto q = CantileverParams::from_quality_factor(kW0, 5.0);
  EXPECT_DOUBLE_EQ(q.damping_ratio, 0.1);
  EXPECT_DOUBLE_EQ(q.quality_factor(), 5.0);
}

}  // namespace
