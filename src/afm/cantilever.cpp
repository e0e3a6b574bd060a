#include "sootfit/afm/cantilever.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

namespace sootfit::afm {

CantileverParams CantileverParams::from_frequency_hz(double f0_hz, double damping_ratio) {
  return {2.0 * std::numbers::pi * f0_hz, damping_ratio};
}

CantileverParams CantileverParams::from_quality_factor(double omega0_rad_s,
                                                       double quality_factor) {
  if (!(quality_factor > 0.0))
    throw std::invalid_argument("cantilever: quality factor must be positive");
  return {omega0_rad_s, 0.5 / quality_factor};
}

double CantileverParams::frequency_hz() const {
  return omega0_rad_s / (2.0 * std::numbers::pi);
}

double CantileverParams::quality_factor() const { return 0.5 / damping_ratio; }

CantileverFilter::CantileverFilter(const CantileverParams& params, double sample_interval_s)
    : params_(params), h_(sample_interval_s) {
  const double w0 = params.omega0_rad_s, zeta = params.damping_ratio;
  if (!(std::isfinite(w0) && w0 > 0.0))
    throw std::invalid_argument("cantilever: omega0 must be positive and finite");
  if (!(std::isfinite(h_) && h_ > 0.0))
    throw std::invalid_argument("cantilever: sample interval must be positive and finite");
  if (!(std::isfinite(zeta) && zeta >= 0.0))
    throw std::invalid_argument("cantilever: damping ratio must be finite and >= 0");
  const double H = w0 * h_;  // step length in units of 1/w0
  if (!std::isfinite(H)) throw std::invalid_argument("cantilever: omega0 * interval overflows");

  // Over one step, in the dimensionless time s = (t - t_n)/h in [0, 1], with
  // y = (f, f'/w0), u = input, v = g_{n+1} - g_n:
  //   y' = H [[0, 1], [-1, -2 zeta]] y + H (0, 1) u,   u' = v,   v' = 0,
  // so u(s) = g_n + s v is the first-order hold and exp(M) of this 4x4
  // system maps (y_n, g_n, v) exactly to (y_{n+1}, g_{n+1}, v).
  Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
  M(0, 1) = H;
  M(1, 0) = -H;
  M(1, 1) = -2.0 * zeta * H;
  M(1, 2) = H;
  M(2, 3) = 1.0;
  const Eigen::Matrix4d E = M.exp();
  phi_ = E.topLeftCorner<2, 2>();
  // y_{n+1} = Phi y_n + E02 g_n + E03 (g_{n+1} - g_n).
  gamma1_ = E.block<2, 1>(0, 3);
  gamma0_ = E.block<2, 1>(0, 2) - gamma1_;
}

void CantileverFilter::reset(double f0, double df0) {
  y_ = Eigen::Vector2d(f0, df0 / params_.omega0_rad_s);
  have_prev_ = false;
}

double CantileverFilter::push(double g) {
  if (have_prev_) y_ = phi_ * y_ + gamma0_ * g_prev_ + gamma1_ * g;
  g_prev_ = g;
  have_prev_ = true;
  return y_(0);
}

std::vector<double> filter_series(const CantileverParams& params, double sample_interval_s,
                                  const std::vector<double>& g) {
  CantileverFilter filter(params, sample_interval_s);
  std::vector<double> out;
  out.reserve(g.size());
  for (double gi : g) out.push_back(filter.push(gi));
  return out;
}

}  // namespace sootfit::afm
