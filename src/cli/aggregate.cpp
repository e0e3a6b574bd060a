// sootfit aggregate -n N [--df 1.8] [--kf 1.3] [-R 14e-9] [--seed S] -o FILE
// [--format mackowski|vtk|xyz]: a fractal aggregate of N spheres built by
// tunable PC + CC aggregation (dem/aggregate_generator.hpp), written in units
// of R, with its measured Df, kf and Rg printed.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "commands.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/core/resource_limits.hpp"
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

std::string fixed(double value, int digits) {
  if (!std::isfinite(value)) return "n/a";
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, value);
  return text;
}

int run_aggregate(const AggregateOptions& o) {
  if (o.n < 2) throw InputError("command line", "-n", "expected at least 2 particles, got " + std::to_string(o.n));
  if (const auto problem = limits::generator_problem(o.n)) throw InputError("command line", "-n", *problem);
  if (!(o.df > 1.0 && o.df < 3.0))
    throw InputError("command line", "--df", "expected a fractal dimension in (1, 3), got " + fixed(o.df, 6));
  if (!(o.kf > 0.0) || !std::isfinite(o.kf))
    throw InputError("command line", "--kf", "expected a positive, finite prefactor, got " + fixed(o.kf, 6));
  if (!(o.radius_m > 0.0) || !std::isfinite(o.radius_m))
    throw InputError("command line", "-R", "expected a positive, finite particle radius in metres");
  const io::AggregateFormat format = o.format ? io::aggregate_format_from_string(*o.format, "command line", "--format")
                                              : io::format_from_extension(o.out);

  dem::AggregateTarget target{o.n};
  target.fractal_dimension = o.df;
  target.prefactor = o.kf;
  target.radius_m = o.radius_m;
  target.seed = o.seed;
  const dem::GeneratedAggregate aggregate = dem::generate_aggregate(target);
  io::write_aggregate(o.out, {aggregate.positions_m}, format, o.radius_m);

  char rg[64];
  std::snprintf(rg, sizeof rg, "%.6g m", aggregate.rg_m);
  std::cout << "aggregate: N = " << o.n << ", seed " << o.seed << ", target Df = " << fixed(o.df, 4)
            << ", kf = " << fixed(o.kf, 4) << "\n"
            << "measured: Df = " << fixed(aggregate.fitted_df, 4) << ", kf = " << fixed(aggregate.fitted_kf, 4)
            << " (fit of ln N vs ln(Rg/R) over the " << aggregate.subclusters.size()
            << " sub-clusters it was built from), Rg = " << rg << " = " << fixed(aggregate.rg_m / o.radius_m, 4)
            << " R\n"
            << "written to " << o.out << " (" << io::to_string(format) << ", coordinates in units of R = " << o.radius_m
            << " m)\n";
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
  sub->add_option("-R,--radius", o->radius_m, "Sphere radius R, m")->capture_default_str();
  sub->add_option("--seed", o->seed, "Random seed (same seed, same aggregate)")->capture_default_str();
  sub->add_option("-o,--out", o->out, "Output file; its extension gives the format unless --format is given")
      ->required();
  sub->add_option("--format", o->format, "Output format: mackowski, vtk or xyz (coordinates in units of R)");
  return [sub, o]() { return sub->parsed() ? run_aggregate(*o) : -1; };
}

}  // namespace sootfit::cli
