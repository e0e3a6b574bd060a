#include "sootfit/afm/protocol.hpp"

#include <cmath>

namespace sootfit::afm {

namespace {

// ln cosh(y) without overflow.
double log_cosh(double y) {
  const double a = std::abs(y);
  return a + std::log1p(std::exp(-2.0 * a)) - std::log(2.0);
}

}  // namespace

Protocol::Protocol(Kind kind, double start_z_m) : kind_(kind), z0_(start_z_m) {}

Protocol Protocol::held_at(double z_m) { return Protocol(Kind::Held, z_m); }

Protocol::Protocol(double start_z_m, const LinearProfile& p) : kind_(Kind::Linear), z0_(start_z_m), linear_(p) {
  t_turn_ = (z0_ - p.turnaround_z_m) / p.approach_speed_m_s;
  t_dwell_end_ = t_turn_ + p.dwell_s;
  duration_ = t_dwell_end_ + (p.final_z_m - p.turnaround_z_m) / p.retract_speed_m_s;
}

Protocol::Protocol(double start_z_m, const SmoothReversalProfile& p)
    : kind_(Kind::SmoothReversal), z0_(start_z_m), smooth_profile_(p), duration_(p.duration_s) {}

double Protocol::z(double t) const {
  if (kind_ == Kind::Held) return z0_;
  if (kind_ == Kind::SmoothReversal) {
    const SmoothReversalProfile& p = smooth_profile_;
    const double c = p.sharpness_1_s;
    return z0_ + p.speed_m_s / c * (log_cosh(c * (t - p.t_rev_s)) - log_cosh(c * p.t_rev_s));
  }
  const LinearProfile& p = linear_;
  if (t < t_turn_) return z0_ - p.approach_speed_m_s * t;
  if (t < t_dwell_end_) return p.turnaround_z_m;
  if (t < duration_) return p.turnaround_z_m + p.retract_speed_m_s * (t - t_dwell_end_);
  return p.final_z_m;
}

double Protocol::v(double t) const {
  if (kind_ == Kind::Held) return 0.0;
  if (kind_ == Kind::SmoothReversal) {
    const SmoothReversalProfile& p = smooth_profile_;
    return p.speed_m_s * std::tanh(p.sharpness_1_s * (t - p.t_rev_s));
  }
  if (t < t_turn_) return -linear_.approach_speed_m_s;
  if (t < t_dwell_end_) return 0.0;
  if (t < duration_) return linear_.retract_speed_m_s;
  return 0.0;
}

double Protocol::approach_speed_m_s() const {
  switch (kind_) {
    case Kind::SmoothReversal: return smooth_profile_.speed_m_s;
    case Kind::Linear: return linear_.approach_speed_m_s;
    case Kind::Held: break;
  }
  return 0.0;
}

}  // namespace sootfit::afm
