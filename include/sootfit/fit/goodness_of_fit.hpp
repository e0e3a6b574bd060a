#pragma once
#include <string>

// How well a model describes data, as a probability: the chi-square p-value.
namespace sootfit::fit {

// Q(a, x) = Gamma(a, x) / Gamma(a): the regularised upper incomplete gamma
// function, for a > 0 and x >= 0 (NaN otherwise).
double regularized_gamma_q(double a, double x);

// The probability that a chi-square variable with `dof` degrees of freedom
// is at least `chi_square`: P(X >= chi_square) = Q(dof / 2, chi_square / 2).
// A small value says that residuals this large are unlikely if the model is
// right and the noise level is the one assumed. NaN when dof <= 0.
double chi_square_p_value(double chi_square, double dof);

// The p-value for people: three significant digits, and "< 1e-300" where it
// underflows to zero ("unknown" for NaN).
std::string p_value_text(double p);

// Below this p-value a report warns that the model does not describe the data
// to within the noise.
inline constexpr double kGoodnessOfFitWarningP = 1e-3;

}  // namespace sootfit::fit
