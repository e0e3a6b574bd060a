#include "checks.hpp"

#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdint>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "sootfit/core/errors.hpp"
#include "sootfit/core/message_text.hpp"
#include "sootfit/core/resource_limits.hpp"

namespace sootfit::cli {

namespace fs = std::filesystem;

CLI::Option* non_negative(CLI::Option* option) {
  return option->check(CLI::Validator(
      [](const std::string& text) {
        std::uint64_t value = 0;
        const char* end = text.data() + text.size();
        const auto [stop, error] = std::from_chars(text.data(), end, value);
        if (text.empty() || error != std::errc() || stop != end)
          return "expected an integer from 0 to 18446744073709551615, got '" + truncate_for_message(text) + "'";
        return std::string();
      },
      ""));
}

CLI::Option* thread_count(CLI::Option* option) {
  return option->check(CLI::Validator(
      [](const std::string& text) {
        int value = -1;
        const char* end = text.data() + text.size();
        const auto [stop, error] = std::from_chars(text.data(), end, value);
        if (text.empty() || error != std::errc() || stop != end || value < 0 || value > kMaxThreads)
          return "expected a number of threads from 0 (all cores) to " + std::to_string(kMaxThreads) + ", got '" +
                 truncate_for_message(text) + "'";
        return std::string();
      },
      ""));
}

std::map<std::string, double> parse_truth(const std::vector<std::string>& items) {
  std::map<std::string, double> truth;
  for (const std::string& t : items) {
    const std::size_t eq = t.find('=');
    const std::string where = "--truth " + truncate_for_message(t);
    if (eq == std::string::npos || eq == 0) throw InputError(kCommandLine, where, "expected name=number");
    try {
      truth[t.substr(0, eq)] = std::stod(t.substr(eq + 1));
    } catch (const std::exception&) {
      throw InputError(kCommandLine, where, "expected name=number");
    }
  }
  return truth;
}

void check_fractal_target(const dem::AggregateTarget& t, const std::string& radius_option) {
  if (t.n < 2) throw InputError(kCommandLine, "-n", "expected at least 2 particles, got " + std::to_string(t.n));
  if (const auto problem = limits::generator_problem(t.n)) throw InputError(kCommandLine, "-n", *problem);
  if (!(t.fractal_dimension > 1.0 && t.fractal_dimension < 3.0))
    throw InputError(kCommandLine, "--df", "expected a fractal dimension in (1, 3), got " + number_text(t.fractal_dimension));
  if (!(t.prefactor > 0.0) || !std::isfinite(t.prefactor))
    throw InputError(kCommandLine, "--kf", "expected a positive, finite prefactor, got " + number_text(t.prefactor));
  if (!radius_option.empty() && !(t.radius_m >= 1e-10 && t.radius_m <= 1e-2))
    throw InputError(kCommandLine, radius_option,
                     "expected a particle radius in metres from 1e-10 to 1e-2, got " + number_text(t.radius_m));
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
  if (path.empty() || !file.has_filename())
    throw InputError(kCommandLine, option, "expected a file name, got '" + truncate_for_message(path) + "'");
  std::error_code ec;
  if (fs::is_directory(file, ec)) throw InputError(kCommandLine, option, path + " is a folder, expected a file name");
  // The writers create the missing folders, then a temporary file beside the
  // output: the nearest folder that exists must be a folder we may write in.
  fs::path existing = file.has_parent_path() ? file.parent_path() : fs::path(".");
  while (!fs::exists(existing, ec) && existing.has_parent_path() && existing != existing.parent_path())
    existing = existing.parent_path();
  if (!fs::exists(existing, ec)) existing = ".";
  if (!fs::is_directory(existing, ec))
    throw InputError(kCommandLine, option,
                     "cannot create the folder of " + path + ": " + existing.string() + " is a file, not a folder");
  if (::access(existing.c_str(), W_OK | X_OK) != 0)
    throw InputError(kCommandLine, option,
                     "cannot write in " + existing.string() + " (for " + path + "): " + std::strerror(errno));
}

void check_distinct_files(const std::vector<NamedFile>& files) {
  const auto resolved = [](const std::string& path) {
    std::error_code ec;
    const fs::path canonical = fs::weakly_canonical(path, ec);  // follows links, for the parts that exist
    return ec ? fs::absolute(path).lexically_normal() : canonical;
  };
  for (std::size_t a = 0; a < files.size(); ++a) {
    for (std::size_t b = a + 1; b < files.size(); ++b) {
      if (resolved(files[a].path) == resolved(files[b].path))
        throw InputError(kCommandLine, files[b].option,
                         files[b].path + " is also the file of " + files[a].option + ": expected a different file");
    }
  }
}

void check_calibration_option(const std::string& option, const std::optional<double>& value) {
  if (value && !(*value > 0 && std::isfinite(*value))) throw InputError(kCommandLine, option, "expected a positive number");
}

}  // namespace sootfit::cli
