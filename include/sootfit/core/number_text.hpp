#pragma once
// Numbers as text for messages and printed summaries, the same everywhere
// and independent of the locale.
#include <string>

namespace sootfit {

// "1e-09", "0.3": a value in %g form with `significant_digits` digits (17
// gives back the exact double).
std::string number_text(double value, int significant_digits = 6);

// "1.8000": fixed notation with `decimals` digits after the point; "n/a" for
// a value that is not finite.
std::string fixed_text(double value, int decimals);

}  // namespace sootfit
