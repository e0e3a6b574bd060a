#pragma once
// A fit configuration (fits/<name>/fit.json, documented in fits/README.md):
// the scene, the measured curves and how their axes map onto the
// simulation, the residual, the fitted parameters and the optimiser pipeline.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sootfit/fit/ensemble.hpp"
#include "sootfit/fit/parameters.hpp"
#include "sootfit/io/json_object.hpp"

namespace sootfit::fit {

enum class AxisMapping { Time, Displacement };
enum class ModelSegment { Approach, Retract, Whole };

struct CurveSpec {
  std::string file;               // resolved path of the measured curve
  std::string axis_column;        // optional hints for the curve reader
  std::string force_column;
  std::string segment;            // measured segment to use ("" = the only one)
  ModelSegment model_segment = ModelSegment::Retract;
  AxisMapping axis = AxisMapping::Displacement;
  double time_scale = 1.0;        // simulated time = time_scale * measured time
  double offset_m = 0.0;          // simulated displacement = measured + offset (or the fitted offset)
  int offset_parameter = -1;      // index of the fitted offset in the parameter set, or -1
  double force_sign = 1.0;        // multiplies the measured force (to make compression positive)
  std::optional<double> noise_N;  // nullopt: estimated from the curve
  nlohmann::json scene_overrides = nlohmann::json::object();  // dotted key -> value, for this curve
  // An instrument file (io::is_instrument_file; README "Instrument files"):
  // which curve of it, the calibration overrides, the axis and the preprocessing.
  bool instrument = false;
  std::size_t curve_index = 0;
  std::optional<double> spring_constant_N_m, sensitivity_m_V;
  std::string calibration_source = "fit configuration";  // what the report says set them
  std::string height_axis;        // "" (piezo, else measured), "piezo", "measured", "separation"
  bool subtract_baseline = false;
  bool origin_at_contact = false;
};

enum class ResidualKind { Pointwise, Features };

struct ResidualSpec {
  ResidualKind kind = ResidualKind::Pointwise;
  std::vector<std::string> features;             // names, see features.hpp
  std::map<std::string, double> feature_sigmas;  // overrides of the default scales
  double rupture_threshold_N = 0.0;              // 0: 5 noise levels
  std::string loss = "none";                     // none, huber, cauchy, soft_l1
  // "none": a feature f enters as f / s (s its scale); "asinh": as
  // asinh(f / s), linear within a few scales and logarithmic beyond, for
  // features whose spread over aggregates is heavy-tailed (fits/README.md).
  std::string feature_transform = "none";
  double loss_scale = 1.0;                       // in units of sigma
};

struct StageSpec {
  std::string method;          // "ceres", "multistart", "grid" or an NLopt algorithm name, e.g. "LN_BOBYQA"
  long max_evaluations = 200;  // forward-model runs
  double max_seconds = 0.0;    // 0: no time budget
  int max_iterations = 50;     // ceres
  double relative_step = 0.01; // ceres: central-difference step in scaled units
  int starts = 1;              // NLopt local methods: parallel multistart points; multistart: K local fits
  std::string local = "ceres"; // multistart: the local method of each start ("ceres" or an NLopt LN_ name)
  std::uint64_t seed = 1;      // stochastic methods and multistart
  double tolerance = 1e-6;     // relative tolerance on the objective / parameters
  int points_per_axis = 0;     // grid: nodes per parameter (its evaluations: points_per_axis^p)
};

struct FitConfig {
  std::string path;                // the fit.json
  std::string dir;                 // its folder: reports are written here
  std::string scene_path;
  nlohmann::json scene_document;   // with the configuration's scene_overrides applied
  std::vector<std::string> scene_override_keys;  // the keys those overrides set
  std::string scene_text;
  std::vector<CurveSpec> curves;
  ResidualSpec residual;
  ParameterSet parameters;
  std::vector<StageSpec> pipeline;
  int threads = 0;                 // 0: all cores
  bool covariance = true;
  bool scale_covariance = true;    // errors scaled by sqrt(reduced chi-square), as lmfit's scale_covar
  // The covariance's central-difference step in scaled units u; 0: the last
  // Ceres stage's relative_step, or 0.01 without one.
  double covariance_step = 0.0;
  bool profile_intervals = false;  // optimizer.intervals = "profile": profile-likelihood intervals too
  bool grid_intervals = false;     // optimizer.intervals = "grid": the profile of the pipeline's (last) grid stage
  EnsembleSpec ensemble;           // the `ensemble` block (ensemble.hpp); enabled = false without one
};

// Reads and checks a fit configuration; bad input throws InputError naming
// the file, the key and what was expected.
FitConfig read_fit_config(const std::string& path);

// The most forward runs a stage may take (a multistart: each start's budget),
// and a whole fit: the start point, every stage and the covariance's 2n + 1.
long stage_budget(const StageSpec& stage);
long evaluation_budget(const FitConfig& config);

// A path relative to the folder of base_file, normalised.
std::string resolve(const std::string& base_file, const std::string& relative);
// A file named at `key` of `where`: InputError unless it is there and is not a folder.
void check_input_file(const io::JsonObject& where, const std::string& key, const std::string& file,
                      const std::string& what);

// The NLopt algorithm names the configuration accepts.
const std::vector<std::string>& nlopt_method_names();

}  // namespace sootfit::fit
