#pragma once
// Features of a force curve, for measured aggregates whose exact geometry is
// unknown (a pointwise match of the sawtooth is not expected there).
// Force positive = compression; the axis runs in the order of the protocol.
#include <map>
#include <string>
#include <vector>

#include "sootfit/fit/fit_config.hpp"
#include "sootfit/fit/fit_result.hpp"

namespace sootfit::fit {

// Names on every axis: max_compression_force_N, max_pull_force_N,
// rupture_count, mean_rupture_drop_N, rupture_drop_q10_N, rupture_drop_q50_N,
// rupture_drop_q90_N (quantiles of the drops, linear interpolation between
// order statistics; 0 without ruptures), max_rupture_drop_N. Three more hold
// an integral, a span and a density over the axis, so their names follow its unit:
//   displacement: work_of_detachment_J (integral of the pull force over the
//                 axis, J), detachment_distance_m (axis span from the first
//                 pull to the last point pulling harder than the threshold, m)
//   time:         impulse_of_detachment_N_s (the same integral, N s),
//                 detachment_duration_s (the same span, s)
//   ruptures_per_um (displacement: ruptures per micrometre of the curve's
//                 axis span, the retraction), ruptures_per_us (time: per microsecond)
const std::vector<std::string>& feature_names(AxisMapping axis);

// The name on `axis` of the feature called `name` on either axis (the name
// itself for the features that do not depend on the axis); "" when `name` is
// no feature.
std::string feature_name_on(AxisMapping axis, const std::string& name);

// A rupture is a rise of the force, from a pulling minimum, by more than
// `threshold_N`; its size is the full rise, up to the highest point before
// the force falls back by more than the threshold (smaller dips, such as
// noise, do not split it). The keys are feature_names(mapping).
std::map<std::string, double> curve_features(const std::vector<double>& axis, const std::vector<double>& force_N,
                                             double threshold_N, AxisMapping mapping);

// The q-quantile (0 <= q <= 1) of values by linear interpolation between the
// order statistics (Hyndman-Fan type 7, numpy's default); 0 for no values.
double quantile(std::vector<double> values, double q);

// Where the features lie on a curve (FeatureMarks, fit_result.hpp).
FeatureMarks feature_marks(const std::vector<double>& force_N, double threshold_N);

// Default scale of a feature's residual given its measured value and the noise level.
double default_feature_sigma(const std::string& name, double measured, double noise_N);

}  // namespace sootfit::fit
