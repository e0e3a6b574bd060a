#include "sootfit/core/number_text.hpp"

#include <cmath>
#include <iomanip>
#include <locale>
#include <sstream>

namespace sootfit {

std::string number_text(double value, int significant_digits) {
  std::ostringstream out;
  out.imbue(std::locale::classic());
  out << std::setprecision(significant_digits) << value;
  return out.str();
}

std::string fixed_text(double value, int decimals) {
  if (!std::isfinite(value)) return "n/a";
  std::ostringstream out;
  out.imbue(std::locale::classic());
  out << std::fixed << std::setprecision(decimals) << value;
  return out.str();
}

}  // namespace sootfit
