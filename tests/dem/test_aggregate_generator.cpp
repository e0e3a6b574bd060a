// Fractal aggregates by tunable PC + CC aggregation (dem/aggregate_generator):
// no overlaps, every sphere connected through contacts, the measured Df and kf
// against the targets, determinism, and `sootfit aggregate` end to end.
//
// How Df and kf are measured here:
//  * fitted_df / fitted_kf: the generator's own measurement, a least-squares
//    fit of ln N_s vs ln(Rg_s/R) over the sub-clusters it was built from (PC
//    clusters of >= 16 spheres and every CC join), Rg_s measured from the
//    final positions. Checked per aggregate and as the mean over seeds. The
//    tunable algorithm places every newcomer so that the joined cluster hits
//    the relation, so this checks that the construction did what it claims
//    (it comes out at the targets to 1e-6); it cannot tell whether the
//    geometry between those clusters is fractal.
//  * kf of the whole aggregate from the relation with the target Df,
//    N (R/Rg)^Df, mean over seeds (the same kind of check).
//  * an independent estimate of Df from the geometry alone, which knows
//    nothing of how the aggregate was built: dem::correlation_dimension, the
//    slope of ln C(r) vs ln r, C(r) the number of particle pairs closer than
//    r, over 8 log-spaced r from 3R to Rg, mean over 20 seeds, for N = 100,
//    300 and 1000; itself checked against a hand count for a straight chain.
// Every aggregate is built once and shared by the tests (about 1 s in all).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "../support/scratch.hpp"
#include "../support/subprocess.hpp"
#include "sootfit/dem/aggregate_generator.hpp"
#include "sootfit/io/aggregate_io.hpp"

using namespace sootfit;
using dem::AggregateTarget;
using dem::GeneratedAggregate;
using dem::Vec3;

namespace {

constexpr double kR = 14e-9;
constexpr double kDf = 1.8;
constexpr double kKf = 1.3;

// The aggregates the statistical tests look at: 5 seeds each for the
// construction's fit, 20 for the correlation dimension (it scatters).
const std::vector<int> kSizes = {100, 300, 1000};
constexpr int kSeeds = 5;
constexpr int kCorrelationSeeds = 20;

const GeneratedAggregate& aggregate(int n, std::uint64_t seed) {
  static std::map<std::pair<int, std::uint64_t>, GeneratedAggregate> cache;
  const auto key = std::make_pair(n, seed);
  auto it = cache.find(key);
  if (it == cache.end()) {
    AggregateTarget target{n};
    target.fractal_dimension = kDf;
    target.prefactor = kKf;
    target.radius_m = kR;
    target.seed = seed;
    it = cache.emplace(key, dem::generate_aggregate(target)).first;
  }
  return it->second;
}

double min_pair_distance(const std::vector<Vec3>& x) {
  double d2 = INFINITY;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t j = i + 1; j < x.size(); ++j) d2 = std::min(d2, (x[i] - x[j]).squaredNorm());
  return std::sqrt(d2);
}

// Number of connected components of the graph of pairs whose centre distance
// is within [2R - below, 2R + above] (brute force, union-find).
int components(const std::vector<Vec3>& x, double below, double above) {
  std::vector<int> parent(x.size());
  std::iota(parent.begin(), parent.end(), 0);
  const auto find = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  int count = static_cast<int>(x.size());
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t j = i + 1; j < x.size(); ++j) {
      const double d = (x[i] - x[j]).norm();
      if (d < 2 * kR - below || d > 2 * kR + above) continue;
      const int a = find(static_cast<int>(i)), b = find(static_cast<int>(j));
      if (a != b) parent[a] = b, --count;
    }
  return count;
}

bool same_bits(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::memcmp(a[i].data(), b[i].data(), 3 * sizeof(double)) != 0) return false;
  return true;
}

}  // namespace

TEST(AggregateGenerator, NoPairOverlaps) {
  for (const int n : kSizes)
    for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
      const GeneratedAggregate& a = aggregate(n, seed);
      ASSERT_EQ(a.positions_m.size(), static_cast<std::size_t>(n));
      EXPECT_GE(min_pair_distance(a.positions_m), 2 * kR * (1 - 1e-9)) << "N = " << n << ", seed " << seed;
    }
}

TEST(AggregateGenerator, EveryParticleConnectedThroughTouchingPairs) {
  for (const int n : kSizes)
    for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
      const std::vector<Vec3>& x = aggregate(n, seed).positions_m;
      // Touching: gap below 1e-3 R...
      EXPECT_EQ(components(x, 2 * kR * 1e-9, 1e-3 * kR), 1) << "N = " << n << ", seed " << seed;
      // ...and in fact every sphere was attached at gap 0, to 1e-9 relative.
      EXPECT_EQ(components(x, 2 * kR * 1e-9, 2 * kR * 1e-9), 1) << "N = " << n << ", seed " << seed;
    }
}

TEST(AggregateGenerator, FittedDfAndKfWithinFivePercentOfTargets) {
  for (const int n : kSizes) {
    double df = 0, kf = 0, kf_whole = 0;
    for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
      const GeneratedAggregate& a = aggregate(n, seed);
      EXPECT_NEAR(a.fitted_df, kDf, 0.05 * kDf) << "N = " << n << ", seed " << seed;
      EXPECT_NEAR(a.fitted_kf, kKf, 0.05 * kKf) << "N = " << n << ", seed " << seed;
      EXPECT_NEAR(a.rg_m, dem::radius_of_gyration(a.positions_m), 1e-12 * a.rg_m);
      df += a.fitted_df / kSeeds;
      kf += a.fitted_kf / kSeeds;
      kf_whole += dem::prefactor_for(a.positions_m, kR, kDf) / kSeeds;
    }
    std::printf("[ measured ] N = %4d, mean over %d seeds: fitted Df %.6f, kf %.6f; N (R/Rg)^Df %.6f\n", n, kSeeds,
                df, kf, kf_whole);
    EXPECT_NEAR(df, kDf, 0.05 * kDf) << "N = " << n;
    EXPECT_NEAR(kf, kKf, 0.05 * kKf) << "N = " << n;
    EXPECT_NEAR(kf_whole, kKf, 0.05 * kKf) << "N = " << n;
  }
}

// The measure of Df that does not come from the building hierarchy (whose
// sub-clusters hit N = kf (Rg/R)^Df by construction, so the fit above checks
// the construction): the correlation dimension of the centres over 3R..Rg.
// Expected within 5 % of Df = 1.8 (below 1.89) in the mean over 20 seeds;
// measured 1.862, 1.849 and 1.823 for N = 100, 300 and 1000 (a finite-size
// excess, shrinking with N, as the scaling range 3R..Rg widens from a factor
// 3.7 to 13). Single aggregates scatter with a standard deviation of 0.058,
// 0.037 and 0.024, so the means are known to 0.013, 0.008 and 0.005: the
// bound is 2.2, 5 and 12 standard errors away (with 5 seeds the N = 100 mean
// came within 0.004 of it).
TEST(AggregateGenerator, CorrelationDimensionOfTheGeometryNearTarget) {
  for (const int n : kSizes) {
    const int seeds = kCorrelationSeeds;
    double sum = 0, sum2 = 0;
    for (std::uint64_t seed = 1; seed <= static_cast<std::uint64_t>(seeds); ++seed) {
      const double d = dem::correlation_dimension(aggregate(n, seed).positions_m, kR);
      sum += d, sum2 += d * d;
    }
    const double mean = sum / seeds, sd = std::sqrt((sum2 - seeds * mean * mean) / (seeds - 1));
    std::printf("[ measured ] N = %4d, %d seeds: correlation dimension over 3R..Rg %.4f, sd %.4f, standard error %.4f\n",
                n, seeds, mean, sd, sd / std::sqrt(seeds));
    EXPECT_NEAR(mean, kDf, 0.05 * kDf) << "N = " << n;
  }
}

// Against a count done by hand: a straight chain of N spheres 2R apart has
// N - m pairs at distance 2mR, so C(r) = sum of (N - m) over 2mR < r; the
// least-squares slope of ln C at the 8 radii 3R (Rg/3R)^(k/7) is computed here
// from that sum. A chain is one-dimensional: the slope is near 1 (1.055 here:
// at small r the count is a staircase).
TEST(AggregateGenerator, CorrelationDimensionOfAChainMatchesTheAnalyticCount) {
  constexpr int kN = 200;
  std::vector<Vec3> chain;
  for (int i = 0; i < kN; ++i) chain.emplace_back(2.0 * kR * i, 0.0, 0.0);
  const double rg = dem::radius_of_gyration(chain);
  EXPECT_NEAR(rg, 2.0 * kR * std::sqrt((kN * kN - 1.0) / 12.0), 1e-12 * rg);  // sum of squares of 0..N-1
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int k = 0; k < 8; ++k) {
    const double r = 3.0 * kR * std::pow(rg / (3.0 * kR), k / 7.0);
    double pairs = 0;
    for (int m = 1; 2.0 * kR * m < r; ++m) pairs += kN - m;
    const double x = std::log(r), y = std::log(pairs);
    sx += x, sy += y, sxx += x * x, sxy += x * y;
  }
  const double expected = (8 * sxy - sx * sy) / (8 * sxx - sx * sx);
  std::printf("[ expected ] chain of %d: correlation dimension %.6f\n", kN, expected);
  EXPECT_NEAR(dem::correlation_dimension(chain, kR), expected, 1e-9);
  EXPECT_NEAR(expected, 1.0, 0.15);
  // Too small to have a scaling range: Rg < 3R.
  EXPECT_TRUE(std::isnan(dem::correlation_dimension({Vec3::Zero(), Vec3(2.0 * kR, 0.0, 0.0)}, kR)));
}

TEST(AggregateGenerator, SubClustersAreTheBuildingHierarchy) {
  const GeneratedAggregate& a = aggregate(300, 1);
  ASSERT_FALSE(a.subclusters.empty());
  EXPECT_EQ(a.subclusters.back().begin, 0);
  EXPECT_EQ(a.subclusters.back().end, 300);
  for (const dem::SubCluster& s : a.subclusters) {
    EXPECT_GE(s.size(), 3);
    EXPECT_GE(s.begin, 0);
    EXPECT_LE(s.end, 300);
    // Each one hits the relation (the PC clusters from 16 spheres on here).
    if (s.size() >= dem::default_fit_min_size(300)) {
      const double rg = dem::radius_of_gyration(a.positions_m, s.begin, s.end) / kR;
      EXPECT_NEAR(rg, std::pow(s.size() / kKf, 1 / kDf), 1e-9 * rg) << s.begin << ".." << s.end;
    }
  }
  // Centre of mass at the origin.
  Vec3 cm = Vec3::Zero();
  for (const Vec3& p : a.positions_m) cm += p / 300.0;
  EXPECT_LT(cm.norm(), 1e-12 * a.rg_m);
}

TEST(AggregateGenerator, SameSeedSameBitsDifferentSeedDifferent) {
  AggregateTarget target{300};
  target.seed = 7;
  const GeneratedAggregate a = dem::generate_aggregate(target);
  const GeneratedAggregate b = dem::generate_aggregate(target);
  EXPECT_TRUE(same_bits(a.positions_m, b.positions_m));
  EXPECT_EQ(std::memcmp(&a.rg_m, &b.rg_m, sizeof(double)), 0);
  target.seed = 8;
  const GeneratedAggregate c = dem::generate_aggregate(target);
  ASSERT_EQ(c.positions_m.size(), a.positions_m.size());
  EXPECT_FALSE(same_bits(a.positions_m, c.positions_m));
  EXPECT_GT((a.positions_m[10] - c.positions_m[10]).norm(), 1e-3 * kR);
  for (std::uint64_t s = 2; s <= kSeeds; ++s)
    EXPECT_FALSE(same_bits(aggregate(1000, 1).positions_m, aggregate(1000, s).positions_m)) << "seed " << s;
}

TEST(AggregateGenerator, RadiusOnlyScalesTheAggregate) {
  AggregateTarget target{100};
  target.radius_m = 1.0;
  const GeneratedAggregate unit = dem::generate_aggregate(target);
  target.radius_m = kR;
  const GeneratedAggregate scaled = dem::generate_aggregate(target);
  for (std::size_t i = 0; i < unit.positions_m.size(); ++i)
    EXPECT_EQ(scaled.positions_m[i], unit.positions_m[i] * kR) << i;
}

TEST(AggregateGenerator, SmallAggregates) {
  for (const int n : {2, 3, 4, 10, 31, 32, 33}) {
    AggregateTarget target{n};
    target.radius_m = kR;
    const GeneratedAggregate a = dem::generate_aggregate(target);
    ASSERT_EQ(a.positions_m.size(), static_cast<std::size_t>(n));
    EXPECT_GE(min_pair_distance(a.positions_m), 2 * kR * (1 - 1e-9)) << n;
    EXPECT_EQ(components(a.positions_m, 2 * kR * 1e-9, 2 * kR * 1e-9), 1) << n;
    if (n >= 4) {
      EXPECT_NEAR(a.fitted_df, kDf, 0.05 * kDf) << n;
      EXPECT_NEAR(a.fitted_kf, kKf, 0.05 * kKf) << n;
    }
  }
  AggregateTarget pair{2};
  pair.radius_m = kR;
  const GeneratedAggregate two = dem::generate_aggregate(pair);
  EXPECT_NEAR((two.positions_m[0] - two.positions_m[1]).norm(), 2 * kR, 1e-12 * kR);
  EXPECT_NEAR(two.rg_m, kR, 1e-12 * kR);
  EXPECT_TRUE(std::isnan(two.fitted_df));
}

TEST(AggregateGenerator, OtherTargetsAreReached) {
  for (const auto& [df, kf] : std::vector<std::pair<double, double>>{{1.5, 1.3}, {2.1, 1.3}, {1.8, 2.0}, {1.8, 1.0}}) {
    AggregateTarget target{300};
    target.fractal_dimension = df;
    target.prefactor = kf;
    const GeneratedAggregate a = dem::generate_aggregate(target);
    EXPECT_GE(min_pair_distance(a.positions_m), 2 * target.radius_m * (1 - 1e-9));
    EXPECT_NEAR(a.fitted_df, df, 0.05 * df) << df << ", " << kf;
    EXPECT_NEAR(a.fitted_kf, kf, 0.05 * kf) << df << ", " << kf;
  }
}

TEST(AggregateGenerator, BadTargetsThrow) {
  const auto make = [](int n, double df, double kf, double r) {
    AggregateTarget t{n};
    t.fractal_dimension = df;
    t.prefactor = kf;
    t.radius_m = r;
    return t;
  };
  EXPECT_THROW(dem::generate_aggregate(make(1, 1.8, 1.3, kR)), std::invalid_argument);
  EXPECT_THROW(dem::generate_aggregate(make(10, 1.0, 1.3, kR)), std::invalid_argument);
  EXPECT_THROW(dem::generate_aggregate(make(10, 3.0, 1.3, kR)), std::invalid_argument);
  EXPECT_THROW(dem::generate_aggregate(make(10, NAN, 1.3, kR)), std::invalid_argument);
  EXPECT_THROW(dem::generate_aggregate(make(10, 1.8, 0.0, kR)), std::invalid_argument);
  EXPECT_THROW(dem::generate_aggregate(make(10, 1.8, 1.3, -kR)), std::invalid_argument);
}

TEST(AggregateGenerator, UnreachableTargetGivesUpWithAClearError) {
  // Compact clusters (Df 2.5, kf 3) cannot be joined at the distance Gamma
  // without overlapping: the bounded search gives up and says where.
  AggregateTarget target{64};
  target.fractal_dimension = 2.5;
  target.prefactor = 3.0;
  try {
    dem::generate_aggregate(target);
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("cluster-cluster aggregation"), std::string::npos) << what;
    EXPECT_NE(what.find("Df = 2.5"), std::string::npos) << what;
  }
}

// ---- sootfit aggregate ----------------------------------------------------

namespace {

namespace fs = std::filesystem;
using sootfit::test::RunResult;
using sootfit::test::slurp;

std::string joined(const std::vector<std::string>& args) {
  std::string line;
  for (const std::string& a : args) line += (line.empty() ? "" : " ") + a;
  return line;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

class AggregateGeneratorCli : public ::testing::Test {
 protected:
  // Runs `sootfit aggregate ARGS`.
  RunResult run(const std::vector<std::string>& args) const {
    std::vector<std::string> command{"aggregate"};
    command.insert(command.end(), args.begin(), args.end());
    return sootfit::test::run_sootfit(command, dir_);
  }

  std::string file(const std::string& name) const { return (dir_ / name).string(); }

  const sootfit::test::ScratchDir scratch_{"aggregate_cli"};
  const fs::path& dir_ = scratch_.path();
};

TEST_F(AggregateGeneratorCli, WritesTheAggregateAndPrintsDfKfRg) {
  const RunResult r =
      run({"-n", "100", "--df", "1.8", "--kf", "1.3", "-R", "14e-9", "--seed", "3", "-o", file("agg.txt")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "Df = 1.8000")) << r.out;
  EXPECT_TRUE(contains(r.out, "kf = 1.3000")) << r.out;
  EXPECT_TRUE(contains(r.out, "Rg = ")) << r.out;
  EXPECT_TRUE(contains(r.out, "correlation dimension 1.")) << r.out;
  // The same numbers for programs, beside the file.
  const nlohmann::json summary = nlohmann::json::parse(slurp(dir_ / "agg.summary.json"));
  EXPECT_EQ(summary.at("particles"), 100);
  EXPECT_EQ(summary.at("seed"), 3);
  EXPECT_EQ(summary.at("rg_m").get<double>(), aggregate(100, 3).rg_m);
  EXPECT_EQ(summary.at("construction_fit").at("fractal_dimension").get<double>(), aggregate(100, 3).fitted_df);
  EXPECT_EQ(summary.at("correlation_dimension").get<double>(),
            dem::correlation_dimension(aggregate(100, 3).positions_m, kR));
  EXPECT_EQ(summary.at("output_format"), "mackowski");
  const std::vector<Vec3> read =
      io::read_aggregate((dir_ / "agg.txt").string(), io::AggregateFormat::Mackowski, kR).positions_m;
  const GeneratedAggregate& a = aggregate(100, 3);
  ASSERT_EQ(read.size(), a.positions_m.size());
  for (std::size_t i = 0; i < read.size(); ++i)
    EXPECT_LT((read[i] - a.positions_m[i]).norm(), 1e-12 * kR) << i;  // the library's aggregate, to one ulp
}

TEST_F(AggregateGeneratorCli, SameSeedSameBytesDifferentSeedDifferent) {
  for (const char* name : {"a.vtk", "b.vtk", "c.vtk"}) {
    const std::string seed = std::string(name) == "c.vtk" ? "5" : "4";
    ASSERT_EQ(run({"-n", "300", "--seed", seed, "-o", file(name)}).exit_code, 0) << name;
  }
  const std::string a = slurp(dir_ / "a.vtk");
  EXPECT_TRUE(a.starts_with("# vtk DataFile Version")) << a.substr(0, 100);
  EXPECT_EQ(a, slurp(dir_ / "b.vtk"));
  EXPECT_NE(a, slurp(dir_ / "c.vtk"));
  // --format gives the format of a file whose extension does not.
  ASSERT_EQ(run({"-n", "30", "--format", "xyz", "-o", file("d.pos")}).exit_code, 0);
  EXPECT_TRUE(slurp(dir_ / "d.pos").starts_with("x,y,z\n"));
}

TEST_F(AggregateGeneratorCli, BadOptionsExitWithTwo) {
  const std::string x = file("x.txt");
  sootfit::test::write_text(dir_ / "a_file", "not a folder\n");
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"-n", "1", "-o", x}, "-n"},
      {{"-n", "100", "--df", "3", "-o", x}, "--df"},
      {{"-n", "100", "--df", "1", "-o", x}, "--df"},
      {{"-n", "100", "--kf", "0", "-o", x}, "--kf"},
      {{"-n", "100", "--kf", "-1.3", "-o", x}, "--kf"},
      {{"-n", "100", "-R", "0", "-o", x}, "-R"},
      {{"-n", "100", "-R", "1e300", "-o", x}, "-R"},      // Rg would overflow
      {{"-n", "100", "-R", "1e-310", "-o", x}, "-R"},     // Rg would underflow
      {{"-n", "100", "--seed", "-1", "-o", x}, "--seed"},  // would wrap to 2^64 - 1
      {{"-n", "100", "--df", "2.9", "-o", x}, "--df/--kf"},  // in (1, 3) but out of the algorithm's reach
      {{"-n", "100", "-o", file("a_file/x.txt")}, "-o"},   // its folder would be under a file
      {{"-n", "100", "--format", "pdb", "-o", x}, "--format"},
      // The readers would take x.txt for a Mackowski file.
      {{"-n", "100", "--format", "xyz", "-o", x}, "--format: --format xyz contradicts the extension of"},
      {{"-n", "100", "-o", file("x.pdb")}, ".pdb"},
      {{"-o", x}, "--particles"},  // CLI11: "--particles is required"
  };
  for (const auto& [args, mention] : cases) {
    const RunResult r = run(args);
    EXPECT_EQ(r.exit_code, 2) << joined(args) << "\n" << r.err;
    EXPECT_TRUE(contains(r.err, mention)) << joined(args) << "\n" << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "x.txt"));
}
