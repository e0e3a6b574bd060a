// The chi-square p-value against closed forms (suite GoodnessOfFit).
//
// For even degrees of freedom 2k, P(X >= x) is the Poisson tail
// e^(-x/2) sum_{i<k} (x/2)^i / i!, and for one degree of freedom it is
// erfc(sqrt(x/2)); these are computed here independently of the code's
// series and continued fraction.
#include <cmath>

#include <gtest/gtest.h>

#include "sootfit/fit/goodness_of_fit.hpp"

namespace {

using sootfit::fit::chi_square_p_value;

// e^-y sum_{i<k} y^i / i!, summed in long double from the largest term down.
double poisson_tail(int k, double y) {
  long double log_term = -y, sum = 0.0L, largest = -1e300L;
  std::vector<long double> logs;
  for (int i = 0; i < k; ++i) {
    if (i > 0) log_term += std::log(static_cast<long double>(y)) - std::log(static_cast<long double>(i));
    logs.push_back(log_term);
    largest = std::max(largest, log_term);
  }
  for (long double l : logs) sum += std::exp(l - largest);
  return static_cast<double>(std::exp(largest + std::log(sum)));
}

TEST(GoodnessOfFit, TwoDegreesOfFreedomIsAnExponential) {
  for (double x : {0.1, 1.0, 10.0, 100.0, 700.0}) {
    EXPECT_NEAR(chi_square_p_value(x, 2.0) / std::exp(-x / 2.0), 1.0, 1e-12) << x;
  }
}

TEST(GoodnessOfFit, OneDegreeOfFreedomAtTheFivePercentPoint) {
  // 3.841458820694124 is the 95 % quantile of chi-square with 1 dof.
  EXPECT_NEAR(chi_square_p_value(3.841458820694124, 1.0), 0.05, 1e-12);
  EXPECT_NEAR(chi_square_p_value(0.5, 1.0), std::erfc(std::sqrt(0.25)), 1e-12);
}

TEST(GoodnessOfFit, ManyDegreesOfFreedomMatchThePoissonTail) {
  // The sizes of a pointwise fit: 12851 points and 4 parameters would give
  // 12847 dof; 12800 is the nearest even count. At chi-square = dof the
  // p-value is just below one half; at 16106 (a false minimum) it is about
  // 1e-95, and must still be a positive number, not zero or NaN.
  for (double x : {12800.0, 12900.0, 13500.0, 16106.0}) {
    const double expected = poisson_tail(6400, x / 2.0);
    EXPECT_NEAR(chi_square_p_value(x, 12800.0) / expected, 1.0, 1e-9) << x << ": expected " << expected;
  }
  EXPECT_GT(chi_square_p_value(16106.0, 12800.0), 0.0);
  EXPECT_LT(chi_square_p_value(16106.0, 12800.0), 1e-80);
  EXPECT_NEAR(chi_square_p_value(12800.0, 12800.0), 0.4983, 1e-3);
}

TEST(GoodnessOfFit, NoDegreesOfFreedomGiveNoPValue) {
  EXPECT_TRUE(std::isnan(chi_square_p_value(1.0, 0.0)));
  EXPECT_TRUE(std::isnan(chi_square_p_value(1.0, -3.0)));
  EXPECT_EQ(chi_square_p_value(0.0, 5.0), 1.0);
}

}  // namespace
