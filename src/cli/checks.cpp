#include "checks.hpp"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sootfit/core/errors.hpp"
#include "sootfit/core/resource_limits.hpp"

namespace sootfit::cli {

namespace fs = std::filesystem;

std::string number(double value) {
  std::ostringstream o;
  o.precision(6);
  o << value;
  return o.str();
}

CLI::Option* non_negative(CLI::Option* option) {
  return option->check(CLI::Validator(
      [](const std::string& text) {
        return text.find('-') == std::string::npos ? std::string()
                                                   : "expected a non-negative integer, got " + text;
      },
      "UINT", "non-negative"));
}

void check_fractal_target(const dem::AggregateTarget& t, const std::string& radius_option) {
  if (t.n < 2) throw InputError(kCommandLine, "-n", "expected at least 2 particles, got " + std::to_string(t.n));
  if (const auto problem = limits::generator_problem(t.n)) throw InputError(kCommandLine, "-n", *problem);
  if (!(t.fractal_dimension > 1.0 && t.fractal_dimension < 3.0))
    throw InputError(kCommandLine, "--df", "expected a fractal dimension in (1, 3), got " + number(t.fractal_dimension));
  if (!(t.prefactor > 0.0) || !std::isfinite(t.prefactor))
    throw InputError(kCommandLine, "--kf", "expected a positive, finite prefactor, got " + number(t.prefactor));
  if (!radius_option.empty() && !(t.radius_m >= 1e-10 && t.radius_m <= 1e-2))
    throw InputError(kCommandLine, radius_option,
                     "expected a particle radius in metres from 1e-10 to 1e-2, got " + number(t.radius_m));
}

dem::GeneratedAggregate generate_or_explain(const dem::AggregateTarget& target) {
  try {
    return dem::generate_aggregate(target);
  } catch (const dem::GenerationError& e) {
    throw InputError(kCommandLine, "--df/--kf", e.what());
  }
}

void check_output_file(const std::string& option, const std::string& path) {
  const fs::path file(path);
  if (path.empty() || !file.has_filename()) throw InputError(kCommandLine, option, "expected a file name, got '" + path + "'");
  const fs::path folder = file.has_parent_path() ? file.parent_path() : fs::path(".");
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) throw InputError(kCommandLine, option, "cannot create the folder of " + path + ": " + ec.message());
  if (fs::is_directory(file, ec)) throw InputError(kCommandLine, option, path + " is a folder, expected a file name");
  // The writers put a temporary file beside the output and rename it: probe
  // exactly that.
  const fs::path probe = folder / ("." + file.filename().string() + ".probe-" + std::to_string(::getpid()));
  std::ofstream out(probe);
  const int error = errno;
  if (!out) throw InputError(kCommandLine, option, "cannot write in the folder of " + path + ": " + std::strerror(error));
  out.close();
  fs::remove(probe, ec);
}

}  // namespace sootfit::cli
