#pragma once
// Fitted parameters and the map between physical values and the O(1)
// variables the optimisers see: u = ln(theta / theta_0) for "log" scale,
// u = (theta - theta_0) / (upper - lower) for "linear".
#include <string>
#include <vector>

#include <Eigen/Core>

namespace sootfit::fit {

enum class Scale { Linear, Log };

struct FitParameter {
  std::string name;   // dotted scene key, or "curves.<k>.offset_m" for a fitted axis offset
  double initial;
  double lower;
  double upper;
  Scale scale = Scale::Linear;

  double to_scaled(double physical) const;
  double to_physical(double scaled) const;
  // d theta / d u at the scaled value u.
  double derivative(double scaled) const;
};

struct ParameterSet {
  std::vector<FitParameter> parameters;

  std::size_t size() const { return parameters.size(); }
  Eigen::VectorXd initial_scaled() const;
  Eigen::VectorXd lower_scaled() const;
  Eigen::VectorXd upper_scaled() const;
  // Physical values, clamped into the bounds (numeric differences may step
  // slightly outside them).
  Eigen::VectorXd physical(const Eigen::VectorXd& scaled) const;
  std::vector<std::string> names() const;
};

}  // namespace sootfit::fit
