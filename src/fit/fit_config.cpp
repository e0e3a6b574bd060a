#include "sootfit/fit/fit_config.hpp"

#include <algorithm>
#include <filesystem>
#include <fnmatch.h>
#include <sstream>

#include "sootfit/core/message_text.hpp"
#include "sootfit/core/number_text.hpp"
#include "sootfit/fit/ensemble.hpp"
#include "sootfit/fit/features.hpp"
#include "sootfit/fit/parameter_hints.hpp"

#include "sootfit/io/instrument/instrument_curve.hpp"
#include "sootfit/io/json_object.hpp"
#include "sootfit/io/scene_reader.hpp"

namespace sootfit::fit {

using io::JsonObject;
using io::Range;
using nlohmann::json;

const std::vector<std::string>& nlopt_method_names() {
  static const std::vector<std::string> names = {"LN_BOBYQA", "LN_SBPLX",   "LN_NELDERMEAD", "LN_COBYLA",
                                                 "GN_DIRECT_L", "GN_CRS2_LM", "GN_ISRES",      "G_MLSL_LDS"};
  return names;
}

std::string resolve(const std::string& base_file, const std::string& relative) {
  return (std::filesystem::path(base_file).parent_path() / relative).lexically_normal().string();
}

void check_input_file(const JsonObject& where, const std::string& key, const std::string& file,
                      const std::string& what) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) throw where.error(key, truncate_for_message(file) + " is a directory; expected a " + what);
  if (!std::filesystem::exists(file, ec)) throw where.error(key, "no such " + what + ": " + truncate_for_message(file));
}

namespace {

// The keys of a curve that names an instrument file (README "Instrument files").
void read_instrument_keys(const JsonObject& c, CurveSpec& s) {
  s.instrument = true;
  if (c.has("spring_constant_N_m")) s.spring_constant_N_m = c.number("spring_constant_N_m", Range::positive());
  if (c.has("sensitivity_m_V")) s.sensitivity_m_V = c.number("sensitivity_m_V", Range::positive());
  s.height_axis = c.string_or("height", "", {"", "piezo", "measured", "separation"});
  s.subtract_baseline = c.boolean_or("baseline", false);
  s.origin_at_contact = c.boolean_or("contact_point_origin", false);
}

// The curve indices a curve entry stands for: its curve_index, else every
// curve of the file (a force map gives one measured curve per point).
std::vector<std::size_t> instrument_curve_indices(const JsonObject& c, const CurveSpec& s) {
  if (c.has("curve_index")) return {static_cast<std::size_t>(c.integer("curve_index", 0, 100000000))};
  const std::size_t n = io::read_instrument_file(s.file, {s.spring_constant_N_m, s.sensitivity_m_V, "fit configuration"}).size();
  std::vector<std::size_t> all(n);
  for (std::size_t i = 0; i < n; ++i) all[i] = i;
  return all;
}

// The files a `files` pattern names: `*` and `?` in the file name (not in
// the folders), sorted by name; none is an error.
std::vector<std::string> glob_files(const JsonObject& c, const std::string& pattern) {
  const std::filesystem::path path(pattern);
  const std::filesystem::path folder = path.has_parent_path() ? path.parent_path() : ".";
  std::error_code ec;
  if (!std::filesystem::is_directory(folder, ec)) throw c.error("files", "no such folder: " + truncate_for_message(folder.string()));
  std::vector<std::string> out;
  for (const auto& entry : std::filesystem::directory_iterator(folder, ec)) {
    if (entry.is_regular_file(ec) && ::fnmatch(path.filename().c_str(), entry.path().filename().c_str(), FNM_PERIOD) == 0)
      out.push_back((folder / entry.path().filename()).lexically_normal().string());
  }
  std::sort(out.begin(), out.end());
  if (out.empty()) throw c.error("files", "the pattern " + truncate_for_message(pattern) + " matches no file");
  return out;
}

std::vector<CurveSpec> read_curve_file(const JsonObject& c, const std::string& file, std::size_t index,
                                       ParameterSet& params);

// One curve entry: one CurveSpec per file (`file`, or every file of the
// `files` pattern: population mode), and one per curve of an instrument file.
std::vector<CurveSpec> read_curve(const JsonObject& c, const FitConfig& config, std::size_t index, ParameterSet& params) {
  if (c.has("files") && c.has("file")) throw c.error("files", "give either \"file\" or \"files\" (a pattern), not both");
  std::vector<std::string> files;
  if (c.has("files")) {
    files = glob_files(c, resolve(config.path, c.string("files")));
  } else {
    files = {resolve(config.path, c.string("file"))};
    check_input_file(c, "file", files.front(), "curve file");
  }
  std::vector<CurveSpec> out;
  for (const std::string& file : files) {
    for (CurveSpec& spec : read_curve_file(c, file, index + out.size(), params)) out.push_back(std::move(spec));
  }
  return out;
}

// The curves of one file.
std::vector<CurveSpec> read_curve_file(const JsonObject& c, const std::string& file, std::size_t index,
                                       ParameterSet& params) {
  CurveSpec s;
  s.file = file;
  if (io::is_instrument_file(s.file)) read_instrument_keys(c, s);
  const std::vector<std::size_t> indices = s.instrument ? instrument_curve_indices(c, s) : std::vector<std::size_t>{0};
  s.axis_column = c.string_or("axis_column", "");
  s.force_column = c.string_or("force_column", "");
  s.segment = c.string_or("segment", "");
  if (s.instrument && s.segment == "extend") s.segment = "approach";  // the instrument's name for it
  const std::string model = c.string_or("model_segment", "retract", {"approach", "retract", "whole"});
  s.model_segment = model == "approach" ? ModelSegment::Approach
                    : model == "retract" ? ModelSegment::Retract : ModelSegment::Whole;
  s.axis = c.string("axis", {"displacement", "time"}) == "time" ? AxisMapping::Time : AxisMapping::Displacement;
  if (s.axis == AxisMapping::Displacement && s.model_segment == ModelSegment::Whole) {
    throw c.error("model_segment", "on a displacement axis the model must be one sweep: \"approach\" or \"retract\"");
  }
  std::optional<FitParameter> offset;
  if (s.axis == AxisMapping::Time) {
    s.time_scale = c.number_or("time_scale", 1.0, Range::positive());
  } else {
    s.offset_m = c.number_or("offset_m", 0.0, Range::any());
    if (const auto fit_offset = c.optional_object("fit_offset")) {
      offset = FitParameter{"", s.offset_m, fit_offset->number("lower_m", Range::any()),
                            fit_offset->number("upper_m", Range::any()), Scale::Linear};
      if (!(offset->lower < offset->initial && offset->initial < offset->upper)) {
        throw fit_offset->error("lower_m", "offset bounds must enclose offset_m strictly");
      }
      fit_offset->finish();
    }
  }
  s.force_sign = c.number_or("force_sign", 1.0, Range{-1.0, 1.0});
  if (s.force_sign != 1.0 && s.force_sign != -1.0) throw c.error("force_sign", "expected 1 or -1");
  if (c.has("noise_N") && c.value("noise_N").is_string()) {
    c.string("noise_N", {"estimate"});
  } else if (c.has("noise_N")) {
    s.noise_N = c.number("noise_N", Range::positive());
  }
  if (c.has("scene_overrides")) {
    s.scene_overrides = c.value("scene_overrides");
    if (!s.scene_overrides.is_object()) throw c.error("scene_overrides", "expected an object of dotted.key: value");
  }
  c.finish();
  std::vector<CurveSpec> specs;
  for (std::size_t i = 0; i < indices.size(); ++i) {
    specs.push_back(s);
    specs.back().curve_index = indices[i];
    if (offset) {  // each curve of a force map has its own offset
      FitParameter p = *offset;
      p.name = "curves." + std::to_string(index + i) + ".offset_m";
      specs.back().offset_parameter = static_cast<int>(params.size());
      params.parameters.push_back(p);
    }
  }
  return specs;
}

FitParameter read_parameter(const JsonObject& params, const std::string& name, const json& scene,
                            const std::string& scene_path) {
  const json* current = io::find_dotted(scene, name);
  if (current != nullptr && current->is_number_integer()) {
    throw params.error(name, "the scene value at this key is an integer (a count), which cannot be fitted");
  }
  if (current == nullptr || !current->is_number()) {
    const std::string hint = unknown_parameter_hint(scene, name);
    throw params.error(name, "unknown parameter: the scene " + scene_path +
                                 " has no number at that key (parameters are dotted scene keys, e.g. contact.sliding.mu)" +
                                 (hint.empty() ? "" : "; " + hint));
  }
  const JsonObject p = params.object(name);
  FitParameter f;
  f.name = name;
  f.lower = p.number("lower", Range::any());
  f.upper = p.number("upper", Range::any());
  if (!(f.lower < f.upper)) throw p.error("upper", "bounds reversed or empty: lower must be below upper");
  f.initial = p.number_or("initial", current->get<double>(), Range::any());
  if (!(f.lower <= f.initial && f.initial <= f.upper)) {
    throw p.error("initial", "start value " + number_text(f.initial) + " lies outside the bounds [" +
                                 number_text(f.lower) + ", " + number_text(f.upper) + "]");
  }
  const std::string scale = p.string_or("scale", f.lower > 0 ? "log" : "linear", {"log", "linear"});
  f.scale = scale == "log" ? Scale::Log : Scale::Linear;
  if (f.scale == Scale::Log && !(f.lower > 0)) throw p.error("scale", "log scale needs a positive lower bound");
  p.finish();
  return f;
}

std::string axis_text(AxisMapping axis) { return axis == AxisMapping::Time ? "time" : "displacement"; }

// The axes the curves are mapped on, each once.
std::vector<AxisMapping> curve_axes(const std::vector<CurveSpec>& curves) {
  std::vector<AxisMapping> axes;
  for (const CurveSpec& c : curves) {
    if (std::find(axes.begin(), axes.end(), c.axis) == axes.end()) axes.push_back(c.axis);
  }
  return axes;
}

// `name` must be a feature on the axis of some curve. Two features have a
// name on each axis (features.hpp); one named as on the other axis is refused
// with its name on this one.
void check_feature_name(const JsonObject& where, const std::string& key, const std::string& name,
                        const std::vector<AxisMapping>& axes) {
  for (AxisMapping axis : axes) {
    if (feature_name_on(axis, name) == name) return;
  }
  if (feature_name_on(axes.front(), name).empty()) {
    std::vector<std::string> known;
    for (AxisMapping axis : axes) {
      for (const std::string& k : feature_names(axis)) {
        if (std::find(known.begin(), known.end(), k) == known.end()) known.push_back(k);
      }
    }
    std::string list;
    for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
    throw where.error(key, "unknown feature " + truncate_for_message(name) + "; known: " + list);
  }
  // A feature, but not on any curve's axis: then all curves are on the other axis.
  const AxisMapping axis = axes.front();
  const AxisMapping other = axis == AxisMapping::Time ? AxisMapping::Displacement : AxisMapping::Time;
  throw where.error(key, "on a " + axis_text(axis) + " axis this feature is " + feature_name_on(axis, name) + " (" +
                             name + " is its name on a " + axis_text(other) + " axis)");
}

// With curves on both axes, a feature whose name follows the axis is listed
// under both names: each curve is compared by the names of its axis.
void check_names_of_every_axis(const JsonObject& r, const std::vector<std::string>& features,
                               const std::vector<CurveSpec>& curves) {
  for (std::size_t k = 0; k < curves.size(); ++k) {
    for (const std::string& name : features) {
      const std::string here = feature_name_on(curves[k].axis, name);
      if (std::find(features.begin(), features.end(), here) != features.end()) continue;
      throw r.error("features", "curve " + std::to_string(k) + " is on a " + axis_text(curves[k].axis) +
                                    " axis, where the feature " + name + " is " + here +
                                    ": list that name too (each curve uses the names of its axis)");
    }
  }
}

std::vector<std::string> read_feature_list(const JsonObject& r, const std::vector<CurveSpec>& curves) {
  const json& f = r.value("features");
  if (!f.is_array() || f.empty()) throw r.error("features", "expected a non-empty list of feature names");
  std::vector<std::string> features;
  for (const auto& name : f) {
    const std::string n = name.is_string() ? name.get<std::string>() : io::echoed(name);
    check_feature_name(r, "features", n, curve_axes(curves));
    features.push_back(n);
  }
  check_names_of_every_axis(r, features, curves);
  return features;
}

ResidualSpec read_residual(const JsonObject& r, const std::vector<CurveSpec>& curves) {
  ResidualSpec res;
  res.kind = r.string("kind", {"pointwise", "features"}) == "features" ? ResidualKind::Features : ResidualKind::Pointwise;
  if (res.kind == ResidualKind::Features) res.features = read_feature_list(r, curves);
  if (r.has("feature_sigmas")) {
    const JsonObject fs = r.object("feature_sigmas");
    for (const auto& [name, v] : r.value("feature_sigmas").items()) {
      check_feature_name(fs, name, name, curve_axes(curves));
      res.feature_sigmas[name] = fs.number(name, Range::positive());
    }
  }
  res.rupture_threshold_N = r.number_or("rupture_threshold_N", 0.0, Range::non_negative());
  res.loss = r.string_or("loss", "none", {"none", "huber", "cauchy", "soft_l1"});
  res.loss_scale = r.number_or("loss_scale", 1.0, Range::positive());
  res.feature_transform = r.string_or("feature_transform", "none", {"none", "asinh"});
  if (res.feature_transform != "none" && res.kind != ResidualKind::Features)
    throw r.error("feature_transform", "applies to the features residual only (\"kind\": \"features\")");
  r.finish();
  return res;
}

// The grid's evaluations, points_per_axis^parameters; refused above this.
constexpr long kMaxGridPoints = 100000;

StageSpec read_stage(const JsonObject& s, std::size_t parameters) {
  StageSpec st;
  std::vector<std::string> methods = nlopt_method_names();
  methods.insert(methods.begin(), {"ceres", "multistart", "grid"});
  st.method = s.string("method", methods);
  if (st.method == "grid") {
    // Its budget is its size: no max_evaluations, starts or tolerance.
    st.points_per_axis = static_cast<int>(s.integer_or("points_per_axis", 10, 2, 1000));
    double size = 1.0;
    for (std::size_t k = 0; k < parameters; ++k) size *= st.points_per_axis;
    if (size > kMaxGridPoints) {
      throw s.error("points_per_axis", std::to_string(st.points_per_axis) + " points for each of " + std::to_string(parameters) +
                                           " parameters make more than " + std::to_string(kMaxGridPoints) +
                                           " evaluations; a grid suits two or three parameters");
    }
    st.max_evaluations = static_cast<long>(size);
    s.finish();
    return st;
  }
  if (st.method == "multistart") {
    std::vector<std::string> locals{"ceres"};
    for (const std::string& m : nlopt_method_names()) {
      if (m.rfind("LN_", 0) == 0) locals.push_back(m);
    }
    st.local = s.string_or("local", "ceres", locals);
  }
  st.max_evaluations = s.integer_or("max_evaluations", st.max_evaluations, 1, 100000000);
  st.max_seconds = s.number_or("max_seconds", 0.0, Range::non_negative());
  st.max_iterations = static_cast<int>(s.integer_or("max_iterations", st.max_iterations, 1, 100000));
  st.relative_step = s.number_or("relative_step", st.relative_step, Range::positive());
  st.starts = st.method == "multistart" ? static_cast<int>(s.integer_or("starts", 8, 2, 1000))
                                         : static_cast<int>(s.integer_or("starts", 1, 1, 1000));
  st.seed = static_cast<std::uint64_t>(s.integer_or("seed", 1, 0, INT64_MAX));
  st.tolerance = s.number_or("tolerance", st.tolerance, Range::positive());
  s.finish();
  return st;
}

}  // namespace

long stage_budget(const StageSpec& stage) {
  return stage.method == "multistart" ? stage.starts * stage.max_evaluations : stage.max_evaluations;
}

long evaluation_budget(const FitConfig& config) {
  long budget = 1;
  for (const StageSpec& stage : config.pipeline) budget += stage_budget(stage);
  if (config.covariance) budget += 2 * static_cast<long>(config.parameters.size()) + 1;
  return budget;
}

FitConfig read_fit_config(const std::string& path) {
  std::shared_ptr<io::JsonSource> source;
  const json document = io::parse_json_file(path, source);
  const JsonObject root(document, source, "");
  FitConfig config;
  config.path = path;
  config.dir = std::filesystem::path(path).parent_path().string();
  if (config.dir.empty()) config.dir = ".";  // `sootfit fit fit.json`: the current folder
  root.string_or("description", "");

  config.scene_path = resolve(path, root.string("scene"));
  check_input_file(root, "scene", config.scene_path, "scene file");
  {
    std::shared_ptr<io::JsonSource> scene_source;
    config.scene_document = io::parse_json_file(config.scene_path, scene_source);
    config.scene_text = scene_source->text;
  }
  if (root.has("scene_overrides")) {
    const JsonObject o = root.object("scene_overrides");
    for (const auto& [key, value] : root.value("scene_overrides").items()) {
      io::set_dotted(config.scene_document, key, value, path);
      config.scene_override_keys.push_back(key);
      o.value(key);
    }
  }

  if (root.has("parameters")) {
    const JsonObject params = root.object("parameters");
    for (const auto& [name, value] : root.value("parameters").items()) {
      config.parameters.parameters.push_back(read_parameter(params, name, config.scene_document, config.scene_path));
    }
  }

  const json& curves = root.value("curves");
  if (!curves.is_array() || curves.empty()) throw root.error("curves", "expected a non-empty list of curve objects");
  for (std::size_t k = 0; k < curves.size(); ++k) {
    const JsonObject c(curves[k], source, "curves." + std::to_string(k));
    for (CurveSpec& spec : read_curve(c, config, config.curves.size(), config.parameters))
      config.curves.push_back(std::move(spec));
  }
  if (config.parameters.size() == 0) throw root.error("parameters", "no parameter to fit");

  config.residual = read_residual(root.object("residual"), config.curves);
  if (const auto ensemble = root.optional_object("ensemble")) config.ensemble = read_ensemble(*ensemble, source, config);

  const JsonObject opt = root.object("optimizer");
  const json& stages = opt.value("pipeline");
  if (!stages.is_array() || stages.empty()) throw opt.error("pipeline", "expected a non-empty list of stages");
  for (std::size_t k = 0; k < stages.size(); ++k) {
    config.pipeline.push_back(
        read_stage(JsonObject(stages[k], source, "optimizer.pipeline." + std::to_string(k)), config.parameters.size()));
  }
  config.threads = static_cast<int>(opt.integer_or("threads", 0, 0, 1024));
  config.covariance = opt.boolean_or("covariance", true);
  config.scale_covariance = opt.boolean_or("scale_covariance", true);
  if (opt.has("covariance_step")) config.covariance_step = opt.number("covariance_step", Range{0.0, 1.0, true, false});
  const std::string intervals = opt.string_or("intervals", "wald", {"wald", "profile", "grid"});
  config.profile_intervals = intervals == "profile";
  config.grid_intervals = intervals == "grid";
  if (config.profile_intervals && !config.covariance) {
    throw opt.error("intervals", "profile intervals start from the covariance's errors: they need \"covariance\": true");
  }
  if (config.grid_intervals && std::none_of(config.pipeline.begin(), config.pipeline.end(),
                                            [](const StageSpec& st) { return st.method == "grid"; })) {
    throw opt.error("intervals", "grid intervals are the profile of a grid stage: the pipeline needs a {\"method\": \"grid\"} stage");
  }
  opt.finish();
  root.finish();
  return config;
}

}  // namespace sootfit::fit
