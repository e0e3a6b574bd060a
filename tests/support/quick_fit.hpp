#pragma once
// A fit configuration for tests that run `sootfit fit`: the demo fit
// (fits/demo/fit.json) cut to three BOBYQA runs without covariance, about a
// second. It exits with 4 (budget spent before convergence) after writing its
// report.
#include <filesystem>
#include <string>

namespace sootfit::test {

// Writes dir/fit.json and returns its path; the measured curve is the demo's
// unless `curve_file` is given.
std::filesystem::path write_quick_fit(const std::filesystem::path& dir, const std::string& curve_file = "");

}  // namespace sootfit::test
