// The regularised incomplete gamma function by its power series (x < a + 1)
// and its continued fraction (x >= a + 1), evaluated in logarithms so that
// large degrees of freedom (tens of thousands of points) neither overflow nor
// underflow before the final exponential.
#include "sootfit/fit/goodness_of_fit.hpp"

#include <cmath>
#include <limits>
#include <sstream>

namespace sootfit::fit {

namespace {

constexpr double kEpsilon = 1e-15;
constexpr int kMaxTerms = 1000000;  // the series needs about sqrt(a) terms per digit

// log of x^a e^-x / Gamma(a), the prefactor of both expansions.
double log_prefactor(double a, double x) { return a * std::log(x) - x - std::lgamma(a); }

// P(a, x) = sum_{n>=0} x^n / (a (a+1) ... (a+n)) * x^a e^-x / Gamma(a).
double lower_series(double a, double x) {
  double term = 1.0 / a, sum = term;
  for (int n = 1; n < kMaxTerms; ++n) {
    term *= x / (a + n);
    sum += term;
    if (std::abs(term) < std::abs(sum) * kEpsilon) break;
  }
  return std::exp(std::log(sum) + log_prefactor(a, x));
}

// Q(a, x) by the Legendre continued fraction, evaluated with the modified Lentz method.
double upper_fraction(double a, double x) {
  constexpr double tiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
  for (int n = 1; n < kMaxTerms; ++n) {
    const double an = -n * (n - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < kEpsilon) break;
  }
  return std::exp(std::log(h) + log_prefactor(a, x));
}

}  // namespace

double regularized_gamma_q(double a, double x) {
  if (!(a > 0.0) || !(x >= 0.0) || !std::isfinite(a)) return std::numeric_limits<double>::quiet_NaN();
  if (x == 0.0) return 1.0;
  if (std::isinf(x)) return 0.0;
  if (x < a + 1.0) return 1.0 - lower_series(a, x);
  return upper_fraction(a, x);
}

double chi_square_p_value(double chi_square, double dof) {
  if (!(dof > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  return regularized_gamma_q(0.5 * dof, 0.5 * chi_square);
}

std::string p_value_text(double p) {
  if (std::isnan(p)) return "unknown";
  if (p == 0.0) return "< 1e-300";
  std::ostringstream o;
  o.precision(3);
  o << p;
  return o.str();
}

}  // namespace sootfit::fit
