#pragma once
// Features of a force curve, for measured aggregates whose exact geometry is
// unknown (a pointwise match of the sawtooth is not expected there).
// Force positive = compression; the axis runs in the order of the protocol.
#include <map>
#include <string>
#include <vector>

namespace sootfit::fit {

// Names: max_compression_force_N, max_pull_force_N, rupture_count,
// mean_rupture_drop_N, work_of_detachment_J (integral of the pull force over
// the axis), detachment_distance_m (axis span from the first pull to the
// last point pulling harder than the threshold).
const std::vector<std::string>& feature_names();

// A rupture is a rise of the force, from a pulling minimum, by more than
// `threshold_N`; its size is the full rise.
std::map<std::string, double> curve_features(const std::vector<double>& axis, const std::vector<double>& force_N,
                                             double threshold_N);

// Default scale of a feature's residual given its measured value and the noise level.
double default_feature_sigma(const std::string& name, double measured, double noise_N);

}  // namespace sootfit::fit
