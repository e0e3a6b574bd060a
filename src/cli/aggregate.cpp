// sootfit aggregate -n N [--df 1.8] [--kf 1.3] [-R 14e-9] [--seed S] -o FILE
// [--format mackowski|vtk|xyz]: a fractal aggregate of N spheres built by
// tunable PC + CC aggregation (dem/aggregate_generator.hpp), written in units
// of R, with its measured Df, kf and Rg printed and in <OUT stem>.summary.json.
#include <cmath>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "checks.hpp"
#include "commands.hpp"
#include "sootfit/core/atomic_file.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/core/number_text.hpp"
#include "sootfit/dem/aggregate_generator.hpp"
#include "sootfit/io/aggregate_io.hpp"

namespace sootfit::cli {

namespace {

struct AggregateOptions {
  int n = 0;
  double df = 1.8;
  double kf = 1.3;
  double radius_m = 14e-9;
  std::uint64_t seed = 1;
  std::string out;
  std::optional<std::string> format;
};

// Above this N the O(N^2) correlation dimension is not computed (2e8 pairs,
// a few seconds).
constexpr int kMaxCorrelationParticles = 20000;

// The output format: --format, or the extension of -o. `deposit --aggregate`
// and the scenes' default read a file by its extension, so a --format that
// contradicts a known extension is refused; with another extension --format
// is needed.
io::AggregateFormat chosen_format(const AggregateOptions& o) {
  std::optional<io::AggregateFormat> by_extension;
  try {
    by_extension = io::format_from_extension(o.out);
  } catch (const InputError&) {
    if (!o.format) throw;
  }
  if (!o.format) return *by_extension;
  const io::AggregateFormat format = io::aggregate_format_from_string(*o.format, kCommandLine, "--format");
  if (by_extension && *by_extension != format)
    throw InputError(kCommandLine, "--format",
                     "--format " + io::to_string(format) + " contradicts the extension of " + o.out + ", which is read as " +
                         io::to_string(*by_extension) + ": expected --format " + io::to_string(*by_extension) +
                         " or a file name with the extension of the format");
  return format;
}

int run_aggregate(const AggregateOptions& o) {
  if (stop_polling_ends()) return 130;  // the generator does not poll: a signal now ends it
  dem::AggregateTarget target{o.n};
  target.fractal_dimension = o.df;
  target.prefactor = o.kf;
  target.radius_m = o.radius_m;
  target.seed = o.seed;
  check_fractal_target(target, "-R");
  const io::AggregateFormat format = chosen_format(o);
  check_output_file("-o", o.out);
  const std::string summary_file = summary_path_for(o.out).string();
  check_output_file("-o", summary_file);

  const dem::GeneratedAggregate aggregate = generate_or_explain(target);
  create_folder_of(o.out);
  io::write_aggregate(o.out, {aggregate.positions_m}, format, o.radius_m);
  const double correlation_df = o.n <= kMaxCorrelationParticles
                                    ? dem::correlation_dimension(aggregate.positions_m, o.radius_m)
                                    : std::numeric_limits<double>::quiet_NaN();
  const int fitted_clusters = dem::fit_fractal_parameters(aggregate.positions_m, o.radius_m, aggregate.subclusters,
                                                          dem::default_fit_min_size(o.n))
                                  .points;

  const nlohmann::json summary = {
      {"particles", o.n},
      {"radius_m", o.radius_m},
      {"seed", o.seed},
      {"target", {{"fractal_dimension", o.df}, {"prefactor", o.kf}}},
      {"rg_m", aggregate.rg_m},
      {"construction_fit",
       {{"fractal_dimension", aggregate.fitted_df},
        {"prefactor", aggregate.fitted_kf},
        {"subclusters", fitted_clusters},
        {"min_subcluster_size", dem::default_fit_min_size(o.n)}}},
      {"correlation_dimension", correlation_df},  // null when not computed
      {"output", o.out},
      {"output_format", io::to_string(format)},
      {"output_length_unit_m", o.radius_m},
  };
  write_file_atomic(summary_file, summary.dump(2) + "\n");
  std::cout << "aggregate: N = " << o.n << ", seed " << o.seed << ", target Df = " << fixed_text(o.df, 4)
            << ", kf = " << fixed_text(o.kf, 4) << "\n"
            << "measured: Df = " << fixed_text(aggregate.fitted_df, 4) << ", kf = " << fixed_text(aggregate.fitted_kf, 4)
            << (fitted_clusters >= 2 ? " (construction check: fit of ln N vs ln(Rg/R) over the " +
                                           std::to_string(fitted_clusters) + " sub-clusters of at least " +
                                           std::to_string(dem::default_fit_min_size(o.n)) + " spheres it was built from)"
                                     : std::string(" (construction check: too few sub-clusters for a fit)"))
            << ", Rg = " << number_text(aggregate.rg_m) << " m"
            << " = " << fixed_text(aggregate.rg_m / o.radius_m, 4) << " R\n"
            << "geometry: correlation dimension " << fixed_text(correlation_df, 4)
            << " (slope of ln C(r), C(r) the pairs closer than r, over 3R..Rg; independent of the construction; "
               "for Df 1.8, kf 1.3 the mean over seeds is within 5 % of Df from N = 100 on)\n"
            << "written to " << o.out << " (" << io::to_string(format) << ", coordinates in units of R = " << o.radius_m
            << " m), summary " << summary_file << "\n";
  return 0;
}

}  // namespace

Command add_aggregate(CLI::App& app) {
  auto o = std::make_shared<AggregateOptions>();
  CLI::App* sub = app.add_subcommand(
      "aggregate", "Generate a fractal aggregate (N = kf (Rg/R)^Df) by tunable particle-cluster and cluster-cluster "
                   "aggregation");
  sub->add_option("-n,--particles", o->n, "Number of spheres (>= 2)")->required();
  sub->add_option("--df", o->df, "Fractal dimension Df, in (1, 3)")->capture_default_str();
  sub->add_option("--kf", o->kf, "Fractal prefactor kf (> 0)")->capture_default_str();
  sub->add_option("-R,--radius", o->radius_m,
                  "Sphere radius R, m, from 1e-10 to 1e-2 (sets the printed Rg; the file is in units of R)")
      ->capture_default_str();
  non_negative(sub->add_option("--seed", o->seed, "Random seed (same seed, same aggregate)")->capture_default_str());
  sub->add_option("-o,--out", o->out, "Output file; its extension gives the format (.txt/.dat Mackowski, .vtk, .csv/.xyz)")
      ->required();
  sub->add_option("--format", o->format, "Output format: mackowski, vtk or xyz (coordinates in units of R); for a file name whose extension does not say it");
  return [sub, o]() { return sub->parsed() ? run_aggregate(*o) : -1; };
}

}  // namespace sootfit::cli
