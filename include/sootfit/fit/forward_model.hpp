#pragma once
// The forward model as the fitter sees it: physical parameter values in,
// residuals (divided by the noise level) out, one block per measured curve.
// Scene -> Experiment -> apparent force -> mapped onto the measured axis.
#include <atomic>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "sootfit/afm/experiment.hpp"
#include "sootfit/fit/fit_config.hpp"
#include "sootfit/fit/fit_result.hpp"
#include "sootfit/fit/forward_run.hpp"

namespace sootfit::fit {

// One measured curve, prepared for comparison.
struct PreparedCurve {
  CurveSpec spec;
  std::string axis_label;        // "displacement_m" or "time_s"
  std::vector<double> axis;      // measured axis (SI), in protocol order
  std::vector<double> force_N;   // measured force, compression positive
  double sigma_N;                // noise level used
  bool sigma_estimated;
  std::string calibration;       // an instrument curve's calibration and preprocessing (report text)
  std::vector<std::string> residual_features;  // the listed features on this curve's axis (feature residual)
  std::map<std::string, double> features;      // their measured values
  std::map<std::string, double> feature_sigma;
  double rupture_threshold_N;
};

// The simulated counterpart of one curve on the measured axis.
struct ModelCurve {
  std::vector<double> force_N;  // at the measured axis points
  std::map<std::string, double> features;
  // The simulated axis range, and the share of measured points beyond it
  // (compared with the model's end force, which carries no information).
  double axis_min = 0.0, axis_max = 0.0;
  double offset_m = 0.0;  // measured displacement + offset = simulated (0 on a time axis)
  double outside_fraction = 0.0;
  std::size_t unrelaxed_rows = 0;  // quasi-static rows that are not equilibria (out of max_relax_steps)
};

// The warning for a quasi-static model run with rows that are not equilibria
// (empty when every row relaxed).
std::string unrelaxed_warning(const PreparedCurve& curve, const ModelCurve& model);

// The warning for a model curve whose axis does not cover the measured one
// (empty when at most `tolerated` of the points lie beyond it).
std::string axis_range_warning(const PreparedCurve& curve, const ModelCurve& model, double tolerated = 0.01);

// Noise level of a curve from the spread of its point-to-point differences
// (median absolute deviation, robust to the jumps of ruptures):
// sigma = 1.4826 MAD(diff f) / sqrt(2).
double estimate_noise(const std::vector<double>& force_N);

// Linear interpolation on a non-decreasing grid, flat beyond its ends.
double interpolate(const std::vector<double>& x, const std::vector<double>& y, double at);

// The scene document of curve k at the parameter values theta: the scene file
// with the curve's scene_overrides and the scene parameters set, and the keys
// so set (errors at them name the fit configuration, not a line of the scene).
struct CurveSceneDocument {
  nlohmann::json document;
  std::vector<std::string> set_keys;
};
CurveSceneDocument curve_scene_document(const FitConfig& config, std::size_t k, const Eigen::VectorXd& theta);
afm::Scene read_curve_scene(const FitConfig& config, const CurveSceneDocument& scene);

class ForwardModel {
 public:
  // With an ensemble its members are built here, before any forward run
  // (build_ensemble: generated ones `threads` at a time, `log` a line each).
  explicit ForwardModel(const FitConfig& config, int threads = 1,
                        const std::function<void(const std::string&)>& log = {});

  std::size_t curves() const { return curves_.size(); }
  const PreparedCurve& curve(std::size_t k) const { return curves_[k]; }
  std::size_t residual_count(std::size_t k) const;
  const ParameterSet& parameters() const { return config_.parameters; }
  const FitConfig& config() const { return config_; }

  // The ensemble's members (none without an ensemble) and its minimum.
  std::size_t members() const { return members_.size(); }
  const EnsembleMember& member(std::size_t m) const { return members_[m]; }
  int min_members() const { return config_.ensemble.min_members; }
  // The curves that share one simulation (equal scene_overrides), each group
  // in curve order: an ensemble runs every member once per group.
  const std::vector<std::vector<std::size_t>>& scene_groups() const { return groups_; }

  // Scene of curve k at the physical parameter values theta (for ensemble
  // member `member`, or the configuration's own aggregate when it is -1);
  // InputError when it has no tip, or a quasi-static protocol for a curve on
  // a time axis.
  afm::Scene scene(std::size_t k, const Eigen::VectorXd& theta, int member = -1) const;
  // The same as a self-contained forward-run request (forward_run.hpp).
  RunRequest request(std::size_t k, const Eigen::VectorXd& theta, int member = -1) const;
  // Curve k's residual features of a model curve, and the measured ones, in
  // units of their scales s (feature_sigma), f / s or asinh(f / s) (the
  // residual's feature_transform): what the ensemble likelihood compares.
  Eigen::VectorXd scaled_features(std::size_t k, const ModelCurve& model) const;
  Eigen::VectorXd scaled_measured(std::size_t k) const;
  // Curve k's measured features in the scales of curve `scales_of` (the
  // moments likelihood compares all curves in the first one's scales).
  Eigen::VectorXd scaled_measured(std::size_t k, std::size_t scales_of) const;
  // The measurement variance of each of those at the measured value: 1, or
  // 1 / (1 + (y / s)^2) for asinh (its slope squared).
  Eigen::VectorXd measurement_variance(std::size_t k) const;
  // A value in those units back in the feature's own (f = s x or s sinh x).
  double unscaled_feature(std::size_t k, const std::string& name, double scaled) const;
  // The model curve of a finished run of curve k's scene at theta.
  ModelCurve model_curve(std::size_t k, const Eigen::VectorXd& theta, const afm::ExperimentResult& run) const;
  // Residuals of curve k: (model - measured) / sigma, pointwise or per feature.
  Eigen::VectorXd residuals(std::size_t k, const ModelCurve& model) const;

  CurveComparison comparison(std::size_t k, const ModelCurve& model) const;
  std::vector<FeatureComparison> feature_comparison(std::size_t k, const ModelCurve& model) const;

 private:
  bool asinh_features() const;

  const FitConfig& config_;
  std::vector<PreparedCurve> curves_;
  std::vector<EnsembleMember> members_;
  std::vector<std::vector<std::size_t>> groups_;
};

// The simulated apparent-force curve of a finished run on the measured axis
// of `spec`: displacement = z_base(t) - z_base(0) (+ nothing: the offset is
// applied to the measured side), or time / time_scale.
struct SimulatedAxis {
  std::vector<double> axis;
  std::vector<double> force_N;
};
SimulatedAxis simulated_axis(const std::vector<afm::CurveSample>& curve, const CurveSpec& spec);

}  // namespace sootfit::fit
