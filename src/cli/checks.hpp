#pragma once
// Checks of command-line values shared by the subcommands: each failure is an
// InputError that names the option and says what is expected (exit code 2).
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "sootfit/core/number_text.hpp"
#include "sootfit/dem/aggregate_generator.hpp"

namespace sootfit::cli {

// The "file" that command-line errors name.
inline const std::string kCommandLine = "command line";

// Accepts only a plain non-negative integer that fits in 64 bits for an
// option read into an unsigned integer (a minus sign would otherwise wrap
// round to a huge value, and 2^64 be clamped). Returns the option.
CLI::Option* non_negative(CLI::Option* option);

// The parallel runs of -j/--threads: an integer in [0, kMaxThreads] (0: all
// cores), the range of a fit configuration's optimizer.threads. Returns the option.
inline constexpr int kMaxThreads = 1024;
CLI::Option* thread_count(CLI::Option* option);

// The values of --truth name=number (recover, study pipelines); throws an
// InputError naming the item when one is not of that form.
std::map<std::string, double> parse_truth(const std::vector<std::string>& items);

// A fractal target within what the generator accepts: N from 2 up to the
// resource limit (-n), Df in (1, 3) (--df), kf positive (--kf), R in
// [1e-10, 1e-2] m (-R, when radius_option is not empty).
void check_fractal_target(const dem::AggregateTarget& target, const std::string& radius_option);

// generate_aggregate, with a target it cannot reach reported as bad input
// naming --df/--kf.
dem::GeneratedAggregate generate_or_explain(const dem::AggregateTarget& target);

// Before any work is done: checks that an output file can be written (its
// nearest existing folder is a folder we may write in; missing folders are
// made by the writer), so that a long run does not end in an unwritable
// path. Creates nothing. Throws InputError naming the option and the path.
void check_output_file(const std::string& option, const std::string& path);

// A calibration given on the command line (--spring-constant, --sensitivity):
// absent, or positive and finite; else an InputError naming the option.
void check_calibration_option(const std::string& option, const std::optional<double>& value);

// A file a command reads or writes, named by the option that gave it.
struct NamedFile {
  std::string option;  // "-o", "--necks-out", "--aggregate", ...
  std::string path;
};

// Before any work is done: no two of these name the same file (one output
// would replace another, or an input, when it is written). Throws
// InputError naming both options.
void check_distinct_files(const std::vector<NamedFile>& files);

}  // namespace sootfit::cli
