#include "sootfit/fit/parameters.hpp"

#include <algorithm>
#include <cmath>

namespace sootfit::fit {

double FitParameter::to_scaled(double x) const {
  return scale == Scale::Log ? std::log(x / initial) : (x - initial) / (upper - lower);
}

double FitParameter::to_physical(double u) const {
  return scale == Scale::Log ? initial * std::exp(u) : initial + u * (upper - lower);
}

double FitParameter::derivative(double u) const {
  return scale == Scale::Log ? initial * std::exp(u) : (upper - lower);
}

Eigen::VectorXd ParameterSet::initial_scaled() const { return Eigen::VectorXd::Zero(static_cast<Eigen::Index>(size())); }

Eigen::VectorXd ParameterSet::lower_scaled() const {
  Eigen::VectorXd v(size());
  for (std::size_t k = 0; k < size(); ++k) v[k] = parameters[k].to_scaled(parameters[k].lower);
  return v;
}

Eigen::VectorXd ParameterSet::upper_scaled() const {
  Eigen::VectorXd v(size());
  for (std::size_t k = 0; k < size(); ++k) v[k] = parameters[k].to_scaled(parameters[k].upper);
  return v;
}

Eigen::VectorXd ParameterSet::physical(const Eigen::VectorXd& u) const {
  Eigen::VectorXd x(size());
  for (std::size_t k = 0; k < size(); ++k) {
    const FitParameter& p = parameters[k];
    x[k] = std::clamp(p.to_physical(u[k]), p.lower, p.upper);
  }
  return x;
}

std::vector<std::string> ParameterSet::names() const {
  std::vector<std::string> n;
  for (const FitParameter& p : parameters) n.push_back(p.name);
  return n;
}

}  // namespace sootfit::fit
