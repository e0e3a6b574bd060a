#pragma once
// A synthetic measured curve for fit tests: a scene run once in process at
// chosen values, plus seeded Gaussian noise, written as `sootfit synth` writes
// it (time_s,displacement_m,force_N).
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>

namespace sootfit::test {

struct SyntheticCurve {
  std::string scene;                     // scene file
  std::map<std::string, double> values;  // dotted key -> value (overrides and truth)
  double noise_N = 1e-11;
  std::uint64_t seed = 1;
};

// Writes the curve to `path`; returns its number of rows.
std::size_t write_synthetic_curve(const SyntheticCurve& curve, const std::filesystem::path& path);

}  // namespace sootfit::test
