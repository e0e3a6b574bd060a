#pragma once
// The AFM cantilever as a filter on the tip force.
//
// The cantilever is a damped oscillator driven by the tip force g(t):
//   m_c x'' + gamma_c x' + k_c x = g,  apparent force f = k_c x,
// i.e.  f''/w0^2 + (2 zeta/w0) f' + f = g,  transfer function
//   F(s)/G(s) = w0^2 / (s^2 + 2 zeta w0 s + w0^2)   (DC gain 1),
// with w0 = sqrt(k_c/m_c) and damping ratio zeta (1 = critically damped,
// w0^2/(s+w0)^2). Its impulse response for zeta = 1 is w0^2 t e^{-w0 t}.
//
// CantileverFilter is the EXACT discretisation of this system for an input
// that is piecewise linear between samples (first-order hold): at the sample
// times the output equals the continuous solution up to round-off, for any
// w0*h and any zeta >= 0 (under-, critically and over-damped alike).
#include <Eigen/Core>
#include <vector>

namespace sootfit::afm {

struct CantileverParams {
  double omega0_rad_s = 0.0;   // natural angular frequency w0 = sqrt(k_c/m_c) [rad/s]
  double damping_ratio = 1.0;  // zeta >= 0; 1 = critically damped

  // w0 = 2 pi f0.
  static CantileverParams from_frequency_hz(double f0_hz, double damping_ratio = 1.0);
  // zeta = 1/(2Q); throws std::invalid_argument unless Q > 0 (Q = inf gives zeta = 0).
  static CantileverParams from_quality_factor(double omega0_rad_s, double quality_factor);
  double frequency_hz() const;     // w0 / (2 pi)
  double quality_factor() const;   // 1 / (2 zeta)
};

// Streaming filter with a fixed sample interval h. Samples g_0, g_1, ... are
// the input at t = 0, h, 2h, ...; between samples the input is the straight
// line joining them.
//
// Starting state and first sample: the state (f, f') is set at t = 0 (by
// the constructor to rest, f = f' = 0, or by reset()); the first push()
// only records g_0 and returns that state's f: nothing of the input acts
// before t = 0. So a series starting at rest with g_0 = 1, g_1 = 1, ... is a
// true unit step at t = 0 (the input is 0 before t = 0 and 1 on [0, h]),
// not a ramp from 0 to 1 over the first interval. Input that should start
// from zero must start with g_0 = 0.
class CantileverFilter {
 public:
  // Throws std::invalid_argument unless omega0 > 0, interval > 0, their
  // product is finite, and the damping ratio is finite and >= 0.
  CantileverFilter(const CantileverParams& params, double sample_interval_s);

  // Sets the state at the next sample (f in N, df in N/s); the next push()
  // is again a first sample.
  void reset(double f0 = 0.0, double df0 = 0.0);

  // Feeds the next input sample and returns the apparent force at that
  // sample time (for the first sample: the current state's f).
  double push(double g);

  double value() const { return y_(0); }                             // f at the last sample
  double derivative() const { return y_(1) * params_.omega0_rad_s; }  // f' [N/s]
  const CantileverParams& params() const { return params_; }
  double sample_interval() const { return h_; }

 private:
  CantileverParams params_;
  double h_;
  // Dimensionless state y = (f, f'/w0) keeps the step matrices O(1).
  Eigen::Matrix2d phi_;
  Eigen::Vector2d gamma0_, gamma1_;  // weights of g_n and g_{n+1}
  Eigen::Vector2d y_ = Eigen::Vector2d::Zero();
  double g_prev_ = 0.0;
  bool have_prev_ = false;
};

// Filters a whole series from rest (see CantileverFilter: out[0] = 0, and g
// acts from t = 0 with value g[0]); out[i] is the apparent force at t = i h.
std::vector<double> filter_series(const CantileverParams& params, double sample_interval_s,
                                  const std::vector<double>& g);

}  // namespace sootfit::afm
