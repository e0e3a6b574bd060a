#pragma once
// Fractal aggregates of N monodisperse spheres with a chosen fractal dimension
// Df and prefactor kf, N = kf (Rg/R)^Df, built by the tunable algorithm of
// FracVAL (Moran et al. 2019): tunable particle-cluster (PC) aggregation
// builds small clusters, tunable cluster-cluster (CC) aggregation joins them
// pairwise, level by level, into one aggregate.
//
// The key step, for a particle or a cluster (2) joining a cluster (1): the
// distance Gamma between their centres of mass is fixed by the parallel-axis
// theorem so that the joined cluster has the radius of gyration the Df/kf
// relation asks for,
//
//   Gamma^2 = [m3^2 Rg3^2 - m3 (m1 Rg1^2 + m2 Rg2^2)] / (m1 m2),
//   m3 = m1 + m2,  Rg3 = R (m3/kf)^(1/Df),
//
// with m the particle counts and Rg1, Rg2 measured from the clusters as they
// are (a monomer has Rg 0), so every cluster built hits the relation. Then a
// random direction (PC) or a random direction and orientation (CC) is drawn on
// the set of placements where the newcomer touches one chosen particle of the
// cluster exactly (gap 0 to rounding), and kept if no pair overlaps (no pair
// closer than 2R (1 - 1e-9)); otherwise new random candidates are drawn, a
// bounded number of times. (For the first few PC steps the target can be out
// of geometric reach, e.g. three spheres have 1.155 R <= Rg <= 1.633 R: there
// the touching placement closest to Gamma is taken, and the following steps,
// which use the measured Rg, return to the relation.)
//
// Radius of gyration here, everywhere: of the particle centres, every particle
// the same mass, Rg^2 = (1/N) sum |x_i - x_cm|^2 (no 3/5 R^2 term for the
// spheres' own size).
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "sootfit/dem/particles.hpp"

namespace sootfit::dem {

struct AggregateTarget {
  int n;                            // number of spheres, >= 2
  double fractal_dimension = 1.8;   // Df, in (1, 3)
  double prefactor = 1.3;           // kf, > 0
  double radius_m = 14e-9;          // sphere radius R, > 0
  std::uint64_t seed = 1;
};

// A set of particles [begin, end) of an aggregate (indices into its positions).
struct SubCluster {
  int begin;
  int end;
  int size() const { return end - begin; }
};

struct FractalFit {
  double fractal_dimension;  // NaN when fewer than two sub-cluster sizes
  double prefactor;          // NaN likewise
  int points;                // sub-clusters used
};

struct GeneratedAggregate {
  std::vector<Vec3> positions_m;  // centres, centre of mass at the origin
  double rg_m;                    // radius of gyration of the whole aggregate
  double fitted_df, fitted_kf;    // fit_fractal_parameters over `subclusters`, default_fit_min_size
  // The clusters the aggregate was built from, each a contiguous index range:
  // every intermediate PC cluster of at least 3 particles and every cluster
  // made by a CC join (so the whole aggregate too, for N >= 3). Particles are
  // stored in building order so that each of these is contiguous.
  std::vector<SubCluster> subclusters;
};

// No placement was found within the bounded number of attempts: the target
// Df/kf is out of this algorithm's reach for that N and seed (the message
// says where it failed).
struct GenerationError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Builds one aggregate. Same target (seed included), same positions, bitwise.
// Throws std::invalid_argument for a bad target (n < 2, Df outside (1, 3),
// kf or R not positive and finite), GenerationError when it cannot be built.
GeneratedAggregate generate_aggregate(const AggregateTarget& target);

// Radius of gyration of the centres positions[begin, end) (equal masses).
double radius_of_gyration(const std::vector<Vec3>& positions, int begin, int end);
double radius_of_gyration(const std::vector<Vec3>& positions);

// Measured Df and kf: least-squares fit of ln N_s = ln kf + Df ln(Rg_s / R)
// over the given sub-clusters s of at least min_size particles (never fewer
// than 3: two touching spheres have Rg = R whatever Df is), N_s their particle
// counts and Rg_s their radii of gyration measured from the positions. Needs
// two different sizes at least; otherwise both values are NaN.
FractalFit fit_fractal_parameters(const std::vector<Vec3>& positions_m, double radius_m,
                                  const std::vector<SubCluster>& subclusters, int min_size = 3);

// min_size generate_aggregate uses for fitted_df / fitted_kf: min(16, N/2
// rounded up). Below ~16 spheres the relation cannot hold for every Df/kf
// (three spheres have 1.155 R <= Rg <= 1.633 R), so the first PC steps may
// miss it; the steps after them, using the measured Rg, return to it.
int default_fit_min_size(int n);

// Correlation dimension of the geometry, a measure of Df independent of how
// the aggregate was built: the slope of ln C(r) against ln r, C(r) the number
// of centre pairs closer than r, fitted at 8 log-spaced r from 3R to Rg (below
// 3R the count is that of touching neighbours, above Rg the finite size cuts it
// off). O(N^2) time, O(1) memory. NaN when Rg < 3R (too small an aggregate)
// or when no two centres are closer than 3R (scattered spheres).
// The generated soot aggregates (Df 1.8) give 1.89, 1.83 and 1.81 for N = 100,
// 300, 1000 (mean of 5 seeds): a finite-size excess that shrinks with N.
double correlation_dimension(const std::vector<Vec3>& positions_m, double radius_m);

// Prefactor of a single aggregate for a given Df, from the relation itself:
// kf = N (R / Rg)^Df.
double prefactor_for(const std::vector<Vec3>& positions_m, double radius_m, double fractal_dimension);

}  // namespace sootfit::dem
