#include "sootfit/core/resource_limits.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iterator>

#include "sootfit/core/number_text.hpp"

namespace sootfit::limits {

namespace {

// Three digits are enough for estimates.
std::string number(double value) { return number_text(value, 3); }

std::string with_unit(double value, const char* unit) {
  char text[48];
  std::snprintf(text, sizeof text, "%.3g %s", value, unit);
  return text;
}

// "1 particle", "150 particles", "1e+09 particles".
std::string count(double value, const char* singular) {
  return number(value) + " " + singular + (value == 1.0 ? "" : "s");
}

const std::string kWhere = " (limits: include/sootfit/core/resource_limits.hpp)";

}  // namespace

double memory_limit_bytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page <= 0) return 16.0 * (1u << 30);
  return static_cast<double>(pages) * static_cast<double>(page);
}

std::string describe_bytes(double bytes) {
  const char* units[] = {"bytes", "kB", "MB", "GB", "TB", "PB", "EB"};
  std::size_t u = 0;
  while (bytes >= 1000.0 && u + 1 < std::size(units)) {
    bytes /= 1000.0;
    ++u;
  }
  return with_unit(bytes, units[u]);
}

std::string describe_seconds(double seconds) {
  if (seconds < 120.0) return with_unit(seconds, "s");
  if (seconds < 7200.0) return with_unit(seconds / 60.0, "minutes");
  if (seconds < 2.0 * 86400.0) return with_unit(seconds / 3600.0, "hours");
  if (seconds < 730.0 * 86400.0) return with_unit(seconds / 86400.0, "days");
  return with_unit(seconds / (365.25 * 86400.0), "years");
}

std::optional<std::string> run_time_problem(double particles, double steps) {
  const double particle_steps = particles * steps;
  const double seconds = particle_steps / kParticleStepsPerSecond;
  if (seconds <= kMaxRunSeconds) return std::nullopt;
  return "the run would take about " + describe_seconds(seconds) + " of one core (" + count(particles, "particle") +
         " x " + count(steps, "step") + " = " + number(particle_steps) + " particle-steps at " +
         number(kParticleStepsPerSecond) + " a second); at most " + describe_seconds(kMaxRunSeconds) +
         " are accepted" + kWhere;
}

std::optional<std::string> run_memory_problem(double particles, double curve_samples) {
  const double bytes = particles * kSimulationBytesPerParticle + curve_samples * kCurveSampleBytes;
  const double limit = memory_limit_bytes();
  if (bytes <= limit) return std::nullopt;
  return "the run would need about " + describe_bytes(bytes) + " of memory (" + count(particles, "particle") + " at " +
         describe_bytes(kSimulationBytesPerParticle) + ", " + count(curve_samples, "curve row") + " at " +
         describe_bytes(kCurveSampleBytes) + "); at most this machine's memory, " + describe_bytes(limit) +
         ", is accepted" + kWhere;
}

std::optional<std::string> text_file_problem(const std::string& path, const TextInput& input) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return std::nullopt;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) return std::nullopt;
  const double items = static_cast<double>(size) / input.bytes_per_line;
  const double bytes = items * input.memory_per_item;
  const double memory = memory_limit_bytes();
  if (size <= input.max_file_bytes && bytes <= memory) return std::nullopt;
  return "the file is " + describe_bytes(static_cast<double>(size)) + ": about " + number(items) + " " + input.items +
         " at ~" + number(input.bytes_per_line) + " bytes a line, which would need about " + describe_bytes(bytes) +
         " of memory; " + input.kind + " file of at most " +
         describe_bytes(static_cast<double>(input.max_file_bytes)) + " (and " + describe_bytes(memory) +
         " of memory) is accepted" + kWhere;
}

std::optional<std::string> generator_problem(double particles) {
  const double seconds = kGeneratorSecondsPerParticleSquared * particles * particles;
  const double bytes = kGeneratorBytesPerParticle * particles;
  const double memory = memory_limit_bytes();
  if (seconds <= kMaxRunSeconds && bytes <= memory) return std::nullopt;
  return "generating " + count(particles, "particle") + " would take about " + describe_seconds(seconds) + " (" +
         number(kGeneratorSecondsPerParticleSquared) + " s x N^2) and " + describe_bytes(bytes) +
         " of memory; at most " + describe_seconds(kMaxRunSeconds) + " and this machine's " + describe_bytes(memory) +
         " are accepted" + kWhere;
}

}  // namespace sootfit::limits
