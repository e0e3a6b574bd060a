#pragma once
// Inputs that would need absurd resources are refused before any large
// allocation, with an estimate of what they would take. Every limit, and every
// rate and size the estimates use, is here with its reason. The checks return
// the problem as text (nullopt when within the limits); the caller throws it
// as an InputError naming its file and key, so a refusal exits with code 2.
#include <cstdint>
#include <optional>
#include <string>

namespace sootfit::limits {

// ---- Rates and sizes behind the estimates. Each errs on the cheap side, so a
// refused input is one that would certainly be too costly.

// Particle-steps per second of one core: the benchmark scenes reach 1.3-1.7e7
// (README, Performance), rounded up.
inline constexpr double kParticleStepsPerSecond = 2e7;
// Memory of a simulation per particle (state, pair list with spring history,
// necks): 0.54 kB measured for a fully necked fractal aggregate of 1e5
// particles; doubled for compact aggregates with more pairs in range.
inline constexpr double kSimulationBytesPerParticle = 1000.0;
// One curve row held in memory until the run ends (afm::CurveSample, 5 doubles).
inline constexpr double kCurveSampleBytes = 40.0;
// `sootfit aggregate`: the generator's time grows as N^2 (measured 2.4e-8 N^2 s
// for N = 1e4 to 1e5 on the loaded 2-core machine; half of that is used) and its
// memory as N (160 bytes a particle measured).
inline constexpr double kGeneratorSecondsPerParticleSquared = 1e-8;
inline constexpr double kGeneratorBytesPerParticle = 512.0;

// ---- The limits.

// One forward run, or one generated aggregate, may take at most 30 days of one
// core: generous for any single run (the published 150-particle run takes 3
// minutes); a fit needs tens to hundreds of them.
inline constexpr double kMaxRunSeconds = 30.0 * 86400.0;

// Memory: at most the machine's RAM (physical memory; 16 GiB if it cannot be
// read). Beyond it the run would swap or be killed.
double memory_limit_bytes();

// Text files read whole into memory. An AFM instrument exports 1e3-1e6 points
// a curve (at most a few tens of MB); a 1 GiB file already holds about 3.6e7
// points. The shipped aggregates have 1 to 1000 particles; 1 GiB holds about
// 1.8e7 particles, which would need 18 GB to simulate.
struct TextInput {
  const char* kind;             // "a measured curve"
  const char* items;            // "points"
  double bytes_per_line;        // a typical line of the file
  double memory_per_item;       // bytes held per item while reading and using it
  std::uintmax_t max_file_bytes;
};
inline constexpr TextInput kMeasuredCurveFile{"a measured curve", "points", 30.0, 150.0, std::uintmax_t{1} << 30};
inline constexpr TextInput kAggregateFile{"an aggregate", "particles", 60.0, kSimulationBytesPerParticle,
                                          std::uintmax_t{1} << 30};

// ---- The checks.

// A run of `particles` x `steps`: its time on one core.
std::optional<std::string> run_time_problem(double particles, double steps);
// A run's memory: the simulation and the curve rows it keeps.
std::optional<std::string> run_memory_problem(double particles, double curve_samples);
// A text file before it is read: its size, and the memory its items would
// need. A path that is not a regular file passes (the reader reports it).
std::optional<std::string> text_file_problem(const std::string& path, const TextInput& input);
// `sootfit aggregate -n N` (and `deposit -n N`): the generator's time and memory.
std::optional<std::string> generator_problem(double particles);

// "1.5 GB", "40 TB" (decimal units) and "3.2 minutes", "1.6 years".
std::string describe_bytes(double bytes);
std::string describe_seconds(double seconds);

}  // namespace sootfit::limits
