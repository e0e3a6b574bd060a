#include "sootfit/fit/forward_model.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <map>
#include <optional>
#include <tuple>

#include "sootfit/core/errors.hpp"
#include "sootfit/core/number_text.hpp"
#include "sootfit/fit/features.hpp"
#include "sootfit/core/number_text.hpp"
#include "sootfit/io/instrument/instrument_curve.hpp"
#include "sootfit/io/instrument/preprocess.hpp"
#include "sootfit/io/measured_curve.hpp"
#include "sootfit/io/scene_reader.hpp"

namespace sootfit::fit {

double estimate_noise(const std::vector<double>& f) {
  if (f.size() < 3) return 0.0;
  std::vector<double> d;
  for (std::size_t i = 1; i < f.size(); ++i) d.push_back(f[i] - f[i - 1]);
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  const double m = median(d);
  for (double& v : d) v = std::abs(v - m);
  return 1.4826 * median(d) / std::sqrt(2.0);
}

double interpolate(const std::vector<double>& x, const std::vector<double>& y, double at) {
  if (at <= x.front()) return y.front();
  if (at >= x.back()) return y.back();
  const auto hi = std::upper_bound(x.begin(), x.end(), at);
  const std::size_t j = static_cast<std::size_t>(hi - x.begin());
  const std::size_t i = j - 1;
  const double w = x[j] > x[i] ? (at - x[i]) / (x[j] - x[i]) : 1.0;
  return y[i] + w * (y[j] - y[i]);
}

SimulatedAxis simulated_axis(const std::vector<afm::CurveSample>& curve, const CurveSpec& spec) {
  SimulatedAxis out;
  if (curve.empty()) return out;
  if (spec.axis == AxisMapping::Time) {
    for (const afm::CurveSample& s : curve) {
      out.axis.push_back(s.time_s / spec.time_scale);
      out.force_N.push_back(s.force_apparent_N);
    }
    return out;
  }
  std::size_t begin = 0, end = curve.size();
  const auto lowest = std::min_element(curve.begin(), curve.end(),
                                       [](const auto& a, const auto& b) { return a.base_z_m < b.base_z_m; });
  const std::size_t turn = static_cast<std::size_t>(lowest - curve.begin());
  if (spec.model_segment == ModelSegment::Approach) end = turn + 1;
  if (spec.model_segment == ModelSegment::Retract) begin = turn;
  const double z0 = curve.front().base_z_m;
  for (std::size_t i = begin; i < end; ++i) {
    out.axis.push_back(curve[i].base_z_m - z0);
    out.force_N.push_back(curve[i].force_apparent_N);
  }
  return out;
}

namespace {

// Interpolation needs a non-decreasing axis: reverse a decreasing one and
// make ties (a dwell) non-decreasing by a running maximum.
SimulatedAxis ascending(SimulatedAxis s) {
  if (s.axis.size() > 1 && s.axis.back() < s.axis.front()) {
    std::reverse(s.axis.begin(), s.axis.end());
    std::reverse(s.force_N.begin(), s.force_N.end());
  }
  for (std::size_t i = 1; i < s.axis.size(); ++i) s.axis[i] = std::max(s.axis[i], s.axis[i - 1]);
  return s;
}

// The listed features that are named as on `axis`, in the listed order (the
// configuration lists both names of a feature when its curves are on both axes).
std::vector<std::string> features_on(AxisMapping axis, const std::vector<std::string>& listed) {
  std::vector<std::string> out;
  for (const std::string& name : listed) {
    if (feature_name_on(axis, name) == name) out.push_back(name);
  }
  return out;
}

std::string calibration_text(const io::Calibration& c, const std::string& unit) {
  return c.value ? number_text(*c.value, 10) + " " + unit + " (" + c.source + ")" : "none";
}

// The instrument files read so far, by file and overrides: a force map's curves are read once.
using InstrumentFiles =
    std::map<std::tuple<std::string, std::optional<double>, std::optional<double>>, std::vector<io::InstrumentCurve>>;

// An instrument file's curve as a measured curve; `calibration` says what was used.
io::MeasuredCurve read_instrument_curve(const CurveSpec& spec, InstrumentFiles& files, std::string& calibration) {
  const auto key = std::tuple{spec.file, spec.spring_constant_N_m, spec.sensitivity_m_V};
  if (!files.count(key))
    files[key] = io::read_instrument_file(spec.file, {spec.spring_constant_N_m, spec.sensitivity_m_V, spec.calibration_source});
  const std::vector<io::InstrumentCurve>& curves = files[key];
  if (spec.curve_index >= curves.size())
    throw InputError(spec.file, "curve " + std::to_string(spec.curve_index),
                     "the file has " + std::to_string(curves.size()) + " curves (curve_index counts from 0)");
  const io::InstrumentCurve& curve = curves[spec.curve_index];
  const io::MeasuredCurve m =
      io::to_measured_curve(curve, {spec.axis == AxisMapping::Time ? "time" : spec.height_axis, spec.subtract_baseline,
                                    spec.origin_at_contact});
  calibration = "curve " + std::to_string(curve.index) + " (" + curve.format + "), axis " + m.axis_column +
                ", spring constant " + calibration_text(curve.spring_constant_N_m, "N/m") + ", sensitivity " +
                calibration_text(curve.sensitivity_m_V, "m/" + curve.signal_unit) +
                (spec.subtract_baseline ? std::string(", baseline subtracted (") + io::kBaselineMethod + ")" : "") +
                (spec.origin_at_contact ? std::string(", axis counted from the contact point (") + io::kContactMethod + ")" : "");
  return m;
}

PreparedCurve prepare(const CurveSpec& spec, const ResidualSpec& residual, InstrumentFiles& files) {
  io::CurveReadOptions options;
  options.axis_column = spec.axis_column;
  options.force_column = spec.force_column;
  std::string calibration;
  const io::MeasuredCurve m =
      spec.instrument ? read_instrument_curve(spec, files, calibration) : io::read_measured_curve(spec.file, options);
  const bool time_axis = m.axis == io::CurveAxis::Time;
  if (time_axis != (spec.axis == AxisMapping::Time)) {
    throw InputError(spec.file, "axis column '" + m.axis_column + "'",
                     std::string("the fit configuration maps this curve as ") +
                         (spec.axis == AxisMapping::Time ? "time" : "displacement") + " but the column holds " +
                         (time_axis ? "time" : "a displacement"));
  }
  const io::CurveSegment* seg = nullptr;
  if (spec.segment.empty()) {
    if (m.segments.size() != 1) {
      throw InputError(spec.file, "", "the curve has " + std::to_string(m.segments.size()) +
                                          " segments: name one in the fit configuration (\"segment\")");
    }
    seg = &m.segments.front();
  } else {
    for (const auto& s : m.segments) {
      if (s.name == spec.segment) seg = &s;
    }
    if (!seg) throw InputError(spec.file, "", "no segment named '" + spec.segment + "' in the curve");
  }
  PreparedCurve p;
  p.spec = spec;
  p.axis_label = time_axis ? "time_s" : "displacement_m";
  p.axis = seg->axis;
  for (double f : seg->force_N) p.force_N.push_back(spec.force_sign * f);
  p.sigma_estimated = !spec.noise_N.has_value();
  p.calibration = calibration;
  p.sigma_N = spec.noise_N ? *spec.noise_N : estimate_noise(p.force_N);
  if (!(p.sigma_N > 0.0)) {
    throw InputError(spec.file, "", "the estimated noise level is zero (a noiseless curve?): give noise_N in the fit configuration");
  }
  p.rupture_threshold_N = residual.rupture_threshold_N > 0 ? residual.rupture_threshold_N : 5.0 * p.sigma_N;
  if (residual.kind == ResidualKind::Features) {
    const auto all = curve_features(p.axis, p.force_N, p.rupture_threshold_N, spec.axis);
    p.residual_features = features_on(spec.axis, residual.features);
    for (const std::string& name : p.residual_features) {
      p.features[name] = all.at(name);
      const auto given = residual.feature_sigmas.find(name);
      p.feature_sigma[name] =
          given != residual.feature_sigmas.end() ? given->second : default_feature_sigma(name, all.at(name), p.sigma_N);
    }
  }
  return p;
}

// A curve the fit can use: at least two points, and residuals whose sum of
// squares stays finite (a noise level of 1e-300 N makes it overflow).
void check_prepared(const PreparedCurve& c, const FitConfig& config, std::size_t k) {
  if (c.axis.size() < 2) {
    throw InputError(c.spec.file, "", "the curve" + std::string(c.spec.segment.empty() ? "" : " segment '" + c.spec.segment + "'") +
                                          " has " + std::to_string(c.axis.size()) + (c.axis.size() == 1 ? " point" : " points") +
                                          ": expected at least 2 to fit");
  }
  double chi_square_of_zero = 0.0;  // of a model that is zero everywhere: the scale of the residuals
  for (double f : c.force_N) chi_square_of_zero += (f / c.sigma_N) * (f / c.sigma_N);
  if (!std::isfinite(chi_square_of_zero)) {
    throw InputError(config.path, "key 'curves." + std::to_string(k) + ".noise_N'",
                     "the noise level " + number_text(c.sigma_N) + " N" + (c.sigma_estimated ? " (estimated)" : "") +
                         " is so small against the forces of " + c.spec.file +
                         " that the chi-square overflows; expected a noise level for which (force / noise_N)^2 summed "
                         "over the curve stays finite");
  }
}

}  // namespace

ForwardModel::ForwardModel(const FitConfig& config, int threads, const std::function<void(const std::string&)>& log)
    : config_(config) {
  InstrumentFiles files;
  for (const CurveSpec& spec : config.curves) {
    curves_.push_back(prepare(spec, config.residual, files));
    check_prepared(curves_.back(), config, curves_.size() - 1);
  }
  for (std::size_t k = 0; k < curves_.size(); ++k) {
    auto same = std::find_if(groups_.begin(), groups_.end(), [&](const std::vector<std::size_t>& g) {
      return config.curves[g.front()].scene_overrides == config.curves[k].scene_overrides;
    });
    if (same == groups_.end()) groups_.push_back({k});
    else same->push_back(k);
  }
  if (config.ensemble.enabled) members_ = build_ensemble(config, threads, log);
  std::size_t residuals = 0;
  for (std::size_t k = 0; k < curves_.size(); ++k) residuals += residual_count(k);
  if (residuals < config.parameters.size()) {
    throw InputError(config.path, "key 'parameters'",
                     std::to_string(config.parameters.size()) + " parameters are fitted to " + std::to_string(residuals) +
                         (config.residual.kind == ResidualKind::Features ? " features" : " points") +
                         ": expected at least as many residuals as fitted parameters");
  }
}

std::size_t ForwardModel::residual_count(std::size_t k) const {
  return config_.residual.kind == ResidualKind::Features ? curves_[k].residual_features.size() : curves_[k].axis.size();
}

CurveSceneDocument curve_scene_document(const FitConfig& config, std::size_t k, const Eigen::VectorXd& theta) {
  CurveSceneDocument scene{config.scene_document, config.scene_override_keys};
  for (const auto& [key, value] : config.curves[k].scene_overrides.items()) {
    io::set_dotted(scene.document, key, value, config.path);
    scene.set_keys.push_back(key);
  }
  for (std::size_t p = 0; p < config.parameters.size(); ++p) {
    const std::string& name = config.parameters.parameters[p].name;
    if (name.rfind("curves.", 0) == 0) continue;  // an axis offset, not a scene value
    io::set_dotted(scene.document, name, theta[static_cast<Eigen::Index>(p)], config.path);
    scene.set_keys.push_back(name);
  }
  return scene;
}

afm::Scene read_curve_scene(const FitConfig& config, const CurveSceneDocument& scene) {
  return io::read_scene_json(scene.document, config.scene_path, config.scene_text, scene.set_keys, "set by " + config.path);
}

RunRequest ForwardModel::request(std::size_t k, const Eigen::VectorXd& theta, int member) const {
  CurveSceneDocument document = curve_scene_document(config_, k, theta);
  if (member >= 0) apply_member(document.document, document.set_keys, members_[static_cast<std::size_t>(member)], config_.path);
  RunRequest r;
  r.scene_path = config_.scene_path;
  r.scene_text = config_.scene_text;
  r.set_by = "set by " + config_.path;
  r.document = std::move(document.document);
  r.set_keys = std::move(document.set_keys);
  r.time_axis = curves_[k].spec.axis == AxisMapping::Time;
  r.fit_path = config_.path;
  r.curve_file = curves_[k].spec.file;
  std::ostringstream label;
  label.precision(6);
  label << "curve " << curves_[k].spec.file;
  if (member >= 0) label << ", member " << members_[static_cast<std::size_t>(member)].name;
  label << " at";
  for (std::size_t p = 0; p < config_.parameters.size(); ++p)
    label << (p ? ", " : " ") << config_.parameters.parameters[p].name << " = " << theta[static_cast<Eigen::Index>(p)];
  r.label = label.str();
  return r;
}

afm::Scene ForwardModel::scene(std::size_t k, const Eigen::VectorXd& theta, int member) const {
  return request_scene(request(k, theta, member));
}

namespace {

// A curve's residual features from `values`, each in units of its scale
// (and through asinh when `asinh`).
Eigen::VectorXd in_feature_scales(const PreparedCurve& c, const std::map<std::string, double>& values, bool asinh) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(c.residual_features.size()));
  for (std::size_t i = 0; i < c.residual_features.size(); ++i) {
    const std::string& name = c.residual_features[i];
    const double x = values.at(name) / c.feature_sigma.at(name);
    out[static_cast<Eigen::Index>(i)] = asinh ? std::asinh(x) : x;
  }
  return out;
}

}  // namespace

bool ForwardModel::asinh_features() const { return config_.residual.feature_transform == "asinh"; }

Eigen::VectorXd ForwardModel::scaled_features(std::size_t k, const ModelCurve& model) const {
  return in_feature_scales(curves_[k], model.features, asinh_features());
}

Eigen::VectorXd ForwardModel::scaled_measured(std::size_t k) const {
  return in_feature_scales(curves_[k], curves_[k].features, asinh_features());
}

Eigen::VectorXd ForwardModel::scaled_measured(std::size_t k, std::size_t scales_of) const {
  return in_feature_scales(curves_[scales_of], curves_[k].features, asinh_features());
}

Eigen::VectorXd ForwardModel::measurement_variance(std::size_t k) const {
  Eigen::VectorXd out = Eigen::VectorXd::Ones(static_cast<Eigen::Index>(curves_[k].residual_features.size()));
  if (!asinh_features()) return out;
  const Eigen::VectorXd x = in_feature_scales(curves_[k], curves_[k].features, false);
  for (Eigen::Index i = 0; i < out.size(); ++i) out[i] = 1.0 / (1.0 + x[i] * x[i]);
  return out;
}

double ForwardModel::unscaled_feature(std::size_t k, const std::string& name, double scaled) const {
  const double s = curves_[k].feature_sigma.at(name);
  return asinh_features() ? s * std::sinh(scaled) : s * scaled;
}

ModelCurve ForwardModel::model_curve(std::size_t k, const Eigen::VectorXd& theta, const afm::ExperimentResult& run) const {
  const PreparedCurve& c = curves_[k];
  const SimulatedAxis sim = ascending(simulated_axis(run.curve, c.spec));
  const double offset = c.spec.offset_parameter >= 0 ? theta[c.spec.offset_parameter] : c.spec.offset_m;
  ModelCurve model;
  model.offset_m = c.spec.axis == AxisMapping::Time ? 0.0 : offset;
  model.unrelaxed_rows = run.unrelaxed_steps;
  model.axis_min = sim.axis.front();
  model.axis_max = sim.axis.back();
  std::size_t outside = 0;
  for (double x : c.axis) {
    const double at = c.spec.axis == AxisMapping::Time ? x : x + offset;
    model.force_N.push_back(interpolate(sim.axis, sim.force_N, at));
    outside += at < model.axis_min || at > model.axis_max;
  }
  model.outside_fraction = c.axis.empty() ? 0.0 : static_cast<double>(outside) / static_cast<double>(c.axis.size());
  if (config_.residual.kind == ResidualKind::Features) {
    model.features = curve_features(c.axis, model.force_N, c.rupture_threshold_N, c.spec.axis);
  }
  return model;
}

std::string unrelaxed_warning(const PreparedCurve& curve, const ModelCurve& model) {
  if (model.unrelaxed_rows == 0) return "";
  return curve.spec.file + ": " + std::to_string(model.unrelaxed_rows) +
         " rows of the quasi-static model run are not equilibria (their relaxation ran out of "
         "protocol.max_relax_steps): the model curve there is not the quasi-static one; raise max_relax_steps or "
         "loosen force_tolerance_N";
}

std::string axis_range_warning(const PreparedCurve& curve, const ModelCurve& model, double tolerated) {
  if (!(model.outside_fraction > tolerated)) return "";
  std::ostringstream o;
  o.precision(4);
  o << curve.spec.file << ": " << 100.0 * model.outside_fraction << " % of the measured points lie outside the simulated run ("
    << curve.axis_label << " from " << model.axis_min << " to " << model.axis_max
    << ", the measured axis mapped onto the model's); they are compared with the model's end force, which tells nothing: "
    << (model.outside_fraction > 0.5 ? "check the curve's axis unit, time_scale or offset, " : "")
    << "extend the scene's protocol, or cut the curve";
  return o.str();
}

Eigen::VectorXd ForwardModel::residuals(std::size_t k, const ModelCurve& model) const {
  const PreparedCurve& c = curves_[k];
  Eigen::VectorXd r(static_cast<Eigen::Index>(residual_count(k)));
  if (config_.residual.kind == ResidualKind::Features && asinh_features()) {
    // In units of the measurement's own spread there: for a model near the
    // measured value the same as below, far from it logarithmic.
    r = (scaled_features(k, model) - scaled_measured(k)).cwiseQuotient(measurement_variance(k).cwiseSqrt());
  } else if (config_.residual.kind == ResidualKind::Features) {
    for (std::size_t i = 0; i < c.residual_features.size(); ++i) {
      const std::string& name = c.residual_features[i];
      r[static_cast<Eigen::Index>(i)] = (model.features.at(name) - c.features.at(name)) / c.feature_sigma.at(name);
    }
  } else {
    for (std::size_t i = 0; i < c.axis.size(); ++i) {
      r[static_cast<Eigen::Index>(i)] = (model.force_N[i] - c.force_N[i]) / c.sigma_N;
    }
  }
  return r;
}

CurveComparison ForwardModel::comparison(std::size_t k, const ModelCurve& model) const {
  const PreparedCurve& c = curves_[k];
  CurveComparison out;
  out.name = c.spec.file;
  out.axis_label = c.axis_label;
  out.axis = c.axis;
  out.measured_N = c.force_N;
  out.fitted_N = model.force_N;
  for (std::size_t i = 0; i < c.axis.size(); ++i) out.residual.push_back((model.force_N[i] - c.force_N[i]) / c.sigma_N);
  out.sigma_N = c.sigma_N;
  out.sigma_estimated = c.sigma_estimated;
  out.covered_from = model.axis_min - model.offset_m;
  out.covered_to = model.axis_max - model.offset_m;
  if (config_.residual.kind == ResidualKind::Features) {
    out.features = true;
    out.measured_marks = feature_marks(c.force_N, c.rupture_threshold_N);
    out.fitted_marks = feature_marks(model.force_N, c.rupture_threshold_N);
  }
  out.calibration = c.calibration;
  return out;
}

std::vector<FeatureComparison> ForwardModel::feature_comparison(std::size_t k, const ModelCurve& model) const {
  const PreparedCurve& c = curves_[k];
  std::vector<FeatureComparison> out;
  const auto fitted =
      model.features.empty() ? curve_features(c.axis, model.force_N, c.rupture_threshold_N, c.spec.axis) : model.features;
  const auto measured = curve_features(c.axis, c.force_N, c.rupture_threshold_N, c.spec.axis);
  for (const std::string& name : feature_names(c.spec.axis)) {
    const auto s = c.feature_sigma.find(name);
    out.push_back({c.spec.file, name, measured.at(name), fitted.at(name),
                   s != c.feature_sigma.end() ? s->second : default_feature_sigma(name, measured.at(name), c.sigma_N)});
  }
  return out;
}

}  // namespace sootfit::fit
