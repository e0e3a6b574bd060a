// report.h5: the fit's curves, history, parameters and statistics.
//
//   /                 attributes config, warnings (strings)
//   /curves/<k>       k = 0, 1, ...: attributes name, axis_label, sigma_N, sigma_estimated;
//                     datasets axis, measured_N, fitted_N, residual (each with a unit)
//   /history          datasets parameters [n_eval, n_par], chi_square [n_eval], cost [n_eval]
//                     (what the optimisers minimised: with an ensemble, chi-square + ln det Sigma);
//                     attribute parameter_names [n_par]
//   /parameters       datasets value, stderr, ci95_lower, ci95_upper, initial, lower, upper,
//                     profile95_lower, profile95_upper (NaN without profile or grid intervals),
//                     at_bound, identifiable [n_par] and correlation [n_par, n_par] (empty
//                     when unknown); attributes names, units, scales [n_par]
//   /features         datasets measured, fitted, sigma; attributes curve, name
//   /statistics       attributes: the numbers and strings of report.json's statistics
//
// Strings are variable-length UTF-8; flags are uint8 0/1; unknown numbers are NaN.
#include <hdf5.h>

#include "sootfit/io/hdf5_handles.hpp"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sootfit/core/atomic_file.hpp"
#include "sootfit/fit/report.hpp"

namespace sootfit::fit {
namespace {

using io::Checker;
using io::Hid;

// Scalar (no length) or rank-1 dataspace.
Hid make_space(const Checker& check, std::optional<hsize_t> length) {
  return {check(length ? H5Screate_simple(1, &*length, nullptr) : H5Screate(H5S_SCALAR),
                "create a dataspace"),
          H5Sclose};
}

Hid vl_string_type(const Checker& check) {
  Hid type(check(H5Tcopy(H5T_C_S1), "create a string type"), H5Tclose);
  check.status(H5Tset_size(type.get(), H5T_VARIABLE), "create a string type");
  check.status(H5Tset_cset(type.get(), H5T_CSET_UTF8), "create a string type");
  return type;
}

void write_attribute(const Checker& check, hid_t object, const std::string& name, hid_t type,
                     hid_t space, const void* data, bool empty = false) {
  const std::string what = "write attribute " + name;
  Hid attribute(
      check(H5Acreate2(object, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), what),
      H5Aclose);
  if (!empty && H5Awrite(attribute.get(), type, data) < 0) check.fail(what);
}

void string_attribute(const Checker& check, hid_t object, const std::string& name,
                      const std::string& value) {
  Hid type = vl_string_type(check);
  Hid space = make_space(check, std::nullopt);
  const char* data = value.c_str();
  write_attribute(check, object, name, type.get(), space.get(), &data);
}

void strings_attribute(const Checker& check, hid_t object, const std::string& name,
                       const std::vector<std::string>& values) {
  Hid type = vl_string_type(check);
  Hid space = make_space(check, values.size());
  std::vector<const char*> data;
  for (const std::string& v : values) data.push_back(v.c_str());
  write_attribute(check, object, name, type.get(), space.get(), data.data(), values.empty());
}

void double_attribute(const Checker& check, hid_t object, const std::string& name, double value) {
  Hid space = make_space(check, std::nullopt);
  Hid attribute(
      check(H5Acreate2(object, name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT),
            "write attribute " + name),
      H5Aclose);
  check.status(H5Awrite(attribute.get(), H5T_NATIVE_DOUBLE, &value), "write attribute " + name);
}

void int_attribute(const Checker& check, hid_t object, const std::string& name,
                   std::int64_t value) {
  Hid space = make_space(check, std::nullopt);
  Hid attribute(
      check(H5Acreate2(object, name.c_str(), H5T_STD_I64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT),
            "write attribute " + name),
      H5Aclose);
  check.status(H5Awrite(attribute.get(), H5T_NATIVE_INT64, &value), "write attribute " + name);
}

void flag_attribute(const Checker& check, hid_t object, const std::string& name, bool value) {
  Hid space = make_space(check, std::nullopt);
  Hid attribute(
      check(H5Acreate2(object, name.c_str(), H5T_STD_U8LE, space.get(), H5P_DEFAULT, H5P_DEFAULT),
            "write attribute " + name),
      H5Aclose);
  const std::uint8_t data = value ? 1 : 0;
  check.status(H5Awrite(attribute.get(), H5T_NATIVE_UINT8, &data), "write attribute " + name);
}

Hid make_group(const Checker& check, hid_t parent, const std::string& name) {
  Hid props(check(io::untimed_creation_list(H5P_GROUP_CREATE), "create group " + name), H5Pclose);
  return {check(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, props.get(), H5P_DEFAULT),
                "create group " + name),
          H5Gclose};
}

// A dataset written at once; unit (if given) as a string attribute.
void write_dataset(const Checker& check, hid_t parent, const std::string& name, hid_t file_type,
                   hid_t mem_type, const std::vector<hsize_t>& dims, const void* data,
                   const char* unit = nullptr) {
  const std::string what = "write dataset " + name;
  Hid space(check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), what),
            H5Sclose);
  Hid props(check(io::untimed_creation_list(H5P_DATASET_CREATE), what), H5Pclose);
  Hid dataset(check(H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT,
                               props.get(), H5P_DEFAULT),
                    what),
              H5Dclose);
  if (H5Sget_simple_extent_npoints(space.get()) > 0 &&
      H5Dwrite(dataset.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    check.fail(what);
  if (unit) string_attribute(check, dataset.get(), "unit", unit);
}

void doubles(const Checker& check, hid_t parent, const std::string& name,
             const std::vector<double>& values, const char* unit = nullptr) {
  write_dataset(check, parent, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {values.size()},
                values.data(), unit);
}

void flags(const Checker& check, hid_t parent, const std::string& name,
           const std::vector<std::uint8_t>& values) {
  write_dataset(check, parent, name, H5T_STD_U8LE, H5T_NATIVE_UINT8, {values.size()},
                values.data());
}

// "displacement_m" -> "m", "time_s" -> "s"; "" when the label has no known SI suffix.
const char* axis_unit(const std::string& label) {
  const auto cut = label.rfind('_');
  if (cut == std::string::npos) return nullptr;
  const std::string suffix = label.substr(cut + 1);
  if (suffix == "m") return "m";
  if (suffix == "s") return "s";
  if (suffix == "N") return "N";
  return nullptr;
}

template <class T, class F>
std::vector<T> column(const std::vector<ParameterResult>& parameters, F field) {
  std::vector<T> out;
  for (const ParameterResult& p : parameters) out.push_back(static_cast<T>(field(p)));
  return out;
}

// /ensemble: members (attribute), probe_particles, per feature row the
// curve and name (attributes) with measured, mean, geometric_sd,
// measurement_sd, total_sd and member_values [features x members]; the
// member-count table as ci95_m_lower/upper and ci95_2m_lower/upper per parameter.
void write_ensemble(const Checker& check, hid_t file, const EnsembleResult& e) {
  Hid group = make_group(check, file, "ensemble");
  strings_attribute(check, group.get(), "members", e.members);
  int_attribute(check, group.get(), "min_members", e.min_members);
  int_attribute(check, group.get(), "runs_per_evaluation", e.runs_per_evaluation);
  double_attribute(check, group.get(), "log_det", e.log_det);
  string_attribute(check, group.get(), "feature_transform", e.feature_transform);
  string_attribute(check, group.get(), "likelihood", e.likelihood);
  doubles(check, group.get(), "probe_particles", std::vector<double>(e.probe_particles.begin(), e.probe_particles.end()));
  std::vector<std::string> curves, names;
  std::vector<double> measured, mean, geometric, measurement, total, values;
  for (const EnsembleFeatureResult& f : e.features) {
    curves.push_back(f.curve);
    names.push_back(f.name);
    measured.push_back(f.measured);
    mean.push_back(f.mean);
    geometric.push_back(f.geometric_sd);
    measurement.push_back(f.measurement_sd);
    total.push_back(f.total_sd);
    values.insert(values.end(), f.members.begin(), f.members.end());
  }
  strings_attribute(check, group.get(), "curve", curves);
  strings_attribute(check, group.get(), "name", names);
  doubles(check, group.get(), "measured", measured);
  doubles(check, group.get(), "mean", mean);
  doubles(check, group.get(), "geometric_sd", geometric);
  doubles(check, group.get(), "measurement_sd", measurement);
  doubles(check, group.get(), "total_sd", total);
  write_dataset(check, group.get(), "member_values", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                {e.features.size(), e.members.size()}, values.data(), "feature unit");
  std::vector<double> lo_m, hi_m, lo_2m, hi_2m;
  for (const MemberCountInterval& m : e.member_count) {
    lo_m.push_back(m.lower_m);
    hi_m.push_back(m.upper_m);
    lo_2m.push_back(m.lower_2m);
    hi_2m.push_back(m.upper_2m);
  }
  doubles(check, group.get(), "ci95_m_lower", lo_m);
  doubles(check, group.get(), "ci95_m_upper", hi_m);
  doubles(check, group.get(), "ci95_2m_lower", lo_2m);
  doubles(check, group.get(), "ci95_2m_upper", hi_2m);
}

void write_contents(const Checker& check, hid_t file, const FitResult& result) {
  string_attribute(check, file, "creator", "sootfit");
  string_attribute(check, file, "config", result.config);
  strings_attribute(check, file, "warnings", result.warnings);

  Hid curves = make_group(check, file, "curves");
  for (std::size_t k = 0; k < result.curves.size(); ++k) {
    const CurveComparison& c = result.curves[k];
    Hid group = make_group(check, curves.get(), std::to_string(k));
    string_attribute(check, group.get(), "name", c.name);
    string_attribute(check, group.get(), "axis_label", c.axis_label);
    double_attribute(check, group.get(), "sigma_N", c.sigma_N);
    flag_attribute(check, group.get(), "sigma_estimated", c.sigma_estimated);
    doubles(check, group.get(), "axis", c.axis, axis_unit(c.axis_label));
    doubles(check, group.get(), "measured_N", c.measured_N, "N");
    doubles(check, group.get(), "fitted_N", c.fitted_N, "N");
    doubles(check, group.get(), "residual", c.residual, "1");
  }

  const std::vector<std::string> names =
      column<std::string>(result.parameters, [](const ParameterResult& p) { return p.name; });
  const hsize_t n_par = result.parameters.size();
  Hid history = make_group(check, file, "history");
  std::vector<double> flat;
  flat.reserve(result.history_parameters.size() * n_par);
  for (const auto& row : result.history_parameters) flat.insert(flat.end(), row.begin(), row.end());
  write_dataset(check, history.get(), "parameters", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                {result.history_parameters.size(), n_par}, flat.data());
  doubles(check, history.get(), "chi_square", result.history_chi_square, "1");
  if (!result.history_cost.empty()) doubles(check, history.get(), "cost", result.history_cost, "1");
  strings_attribute(check, history.get(), "parameter_names", names);

  Hid parameters = make_group(check, file, "parameters");
  strings_attribute(check, parameters.get(), "names", names);
  strings_attribute(
      check, parameters.get(), "units",
      column<std::string>(result.parameters, [](const ParameterResult& p) { return p.unit; }));
  strings_attribute(
      check, parameters.get(), "scales",
      column<std::string>(result.parameters, [](const ParameterResult& p) { return p.scale; }));
  const std::pair<const char*, double ParameterResult::*> fields[] = {
      {"value", &ParameterResult::value},           {"stderr", &ParameterResult::stderr_},
      {"ci95_lower", &ParameterResult::ci95_lower}, {"ci95_upper", &ParameterResult::ci95_upper},
      {"initial", &ParameterResult::initial},       {"lower", &ParameterResult::lower},
      {"upper", &ParameterResult::upper},           {"profile95_lower", &ParameterResult::profile_lower},
      {"profile95_upper", &ParameterResult::profile_upper},
  };
  for (const auto& [name, field] : fields)
    doubles(
        check, parameters.get(), name,
        column<double>(result.parameters, [f = field](const ParameterResult& p) { return p.*f; }));
  flags(
      check, parameters.get(), "at_bound",
      column<std::uint8_t>(result.parameters, [](const ParameterResult& p) { return p.at_bound; }));
  flags(check, parameters.get(), "identifiable",
        column<std::uint8_t>(result.parameters,
                             [](const ParameterResult& p) { return p.identifiable; }));
  // Row-major, as HDF5 stores it (Eigen's default is column-major).
  const auto rows = static_cast<std::size_t>(result.correlation.rows());
  const auto cols = static_cast<std::size_t>(result.correlation.cols());
  std::vector<double> correlation;
  for (Eigen::Index i = 0; i < result.correlation.rows(); ++i)
    for (Eigen::Index j = 0; j < result.correlation.cols(); ++j)
      correlation.push_back(result.correlation(i, j));
  write_dataset(check, parameters.get(), "correlation", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                {rows, cols}, correlation.data(), "1");

  Hid features = make_group(check, file, "features");
  std::vector<std::string> feature_curves, feature_names;
  std::vector<double> measured, fitted, sigma;
  for (const FeatureComparison& f : result.features) {
    feature_curves.push_back(f.curve);
    feature_names.push_back(f.name);
    measured.push_back(f.measured);
    fitted.push_back(f.fitted);
    sigma.push_back(f.sigma);
  }
  strings_attribute(check, features.get(), "curve", feature_curves);
  strings_attribute(check, features.get(), "name", feature_names);
  doubles(check, features.get(), "measured", measured);
  doubles(check, features.get(), "fitted", fitted);
  doubles(check, features.get(), "sigma", sigma);

  const FitStatistics& s = result.statistics;
  Hid statistics = make_group(check, file, "statistics");
  string_attribute(check, statistics.get(), "method", s.method);
  string_attribute(check, statistics.get(), "residual", s.residual);
  int_attribute(check, statistics.get(), "n_evaluations", s.n_evaluations);
  int_attribute(check, statistics.get(), "n_forward_runs", s.n_forward_runs);
  int_attribute(check, statistics.get(), "n_cached_runs", s.n_cached_runs);
  int_attribute(check, statistics.get(), "n_data", s.n_data);
  int_attribute(check, statistics.get(), "n_variables", s.n_variables);
  double_attribute(check, statistics.get(), "chi_square", s.chi_square);
  double_attribute(check, statistics.get(), "reduced_chi_square", s.reduced_chi_square);
  double_attribute(check, statistics.get(), "aic", s.aic);
  double_attribute(check, statistics.get(), "bic", s.bic);
  double_attribute(check, statistics.get(), "wall_seconds", s.wall_seconds);
  string_attribute(check, statistics.get(), "termination", s.termination);
  flag_attribute(check, statistics.get(), "complete", s.complete);
  if (result.ensemble.enabled) write_ensemble(check, file, result.ensemble);
}

}  // namespace

std::string stage_report_hdf5(const std::string& path, const FitResult& result) {
  check_report_input(result);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported through exceptions
  const io::Checker check("fit report", path);
  const std::string tmp = create_temporary_file(path);
  try {
    Hid file(
        check(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), "create " + tmp),
        H5Fclose);
    write_contents(check, file.get(), result);
    if (!file.reset()) check.fail("close " + tmp);
  } catch (...) {
    remove_quietly(tmp);
    throw;
  }
  return tmp;
}

void write_report_hdf5(const std::string& path, const FitResult& result) {
  commit_temporary(stage_report_hdf5(path, result), path);
}

}  // namespace sootfit::fit
