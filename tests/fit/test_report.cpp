#include <chrono>
#include <thread>

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "../support/scratch.hpp"
#include "sootfit/fit/fit_result.hpp"
#include "sootfit/fit/report.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace sootfit::fit;
using sootfit::test::slurp;

constexpr std::size_t kPoints = 50;
constexpr std::size_t kHistory = 30;
constexpr double kSigma = 0.05e-9;  // N

double history_chi_square(std::size_t k) {
  return 47.25 + 2000.0 * std::exp(-0.3 * static_cast<double>(k)) +
         (k % 3 == 1 ? 150.0 / static_cast<double>(k + 1) : 0.0);
}

// A retract curve: adhesion dip and pull-off, then free cantilever.
double force_of(double z, double stiffness) {
  const double contact = 60e-9;
  if (z < contact) return -stiffness * (contact - z) + 0.2e-9;
  return -1.5e-9 * std::exp(-(z - contact) / 25e-9) * (z < 140e-9 ? 1.0 : 0.05);
}

// Two parameters (mu identifiable, the neck stiffness not), one curve of 50
// points, 30 history rows, one warning, a correlation of 0.8.
FitResult sample_result() {
  FitResult r;
  r.config = "fits/chain3_pull.json";

  ParameterResult mu;
  mu.name = "contact.sliding.mu";
  mu.unit = "";
  mu.scale = "linear";
  mu.value = 0.31234;
  mu.stderr_ = 0.015617;
  mu.ci95_lower = 0.28173;
  mu.ci95_upper = 0.34295;
  mu.initial = 0.5;
  mu.lower = 0.0;
  mu.upper = 1.0;
  mu.at_bound = false;
  mu.identifiable = true;

  ParameterResult k;
  k.name = "necks.bending.stiffness";
  k.unit = "N/m";
  k.scale = "log";
  k.value = 2.5e-3;
  k.stderr_ = kUnknown;
  k.ci95_lower = kUnknown;
  k.ci95_upper = kUnknown;
  k.initial = 1e-3;
  k.lower = 1e-5;
  k.upper = 2.5e-3;
  k.at_bound = true;
  k.identifiable = false;
  r.parameters = {mu, k};

  FitStatistics& s = r.statistics;
  s.method = "GN_DIRECT_L -> ceres";
  s.residual = "pointwise";
  s.n_evaluations = static_cast<long>(kHistory);
  s.n_data = static_cast<long>(kPoints);
  s.n_variables = 2;
  s.chi_square = 47.25;
  s.reduced_chi_square = 47.25 / 48.0;
  s.aic = 3.2107;
  s.bic = 7.0348;
  s.wall_seconds = 12.5;
  s.termination = "ceres: function tolerance reached";
  s.complete = true;

  r.correlation = Eigen::MatrixXd::Identity(2, 2);
  r.correlation(0, 1) = r.correlation(1, 0) = 0.8;

  CurveComparison c;
  c.name = "chain3_retract_01.csv";
  c.axis_label = "displacement_m";
  for (std::size_t i = 0; i < kPoints; ++i) {
    const double z = 200e-9 * static_cast<double>(i) / (kPoints - 1);
    const double wiggle = kSigma * std::sin(1.7 * static_cast<double>(i) + 0.3);
    c.axis.push_back(z);
    c.fitted_N.push_back(force_of(z, 0.05));
    c.measured_N.push_back(force_of(z, 0.052) + wiggle);
    c.residual.push_back((c.fitted_N.back() - c.measured_N.back()) / kSigma);
  }
  c.sigma_N = kSigma;
  c.sigma_estimated = true;
  r.curves = {c};

  r.warnings = {"necks.bending.stiffness is at its upper bound (2.5e-03 N/m)"};

  for (std::size_t i = 0; i < kHistory; ++i) {
    const double t = static_cast<double>(i) / kHistory;
    r.history_parameters.push_back({0.5 - 0.19 * t, 1e-3 * (1.0 + 1.5 * t)});
    r.history_chi_square.push_back(history_chi_square(i));
  }
  return r;
}

std::set<std::string> keys_of(const json& object) {
  std::set<std::string> out;
  for (const auto& item : object.items()) out.insert(item.key());
  return out;
}

bool is_png(const fs::path& path) {
  const std::string bytes = slurp(path);
  return bytes.size() > 100 && bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0;
}

std::vector<std::string> leftovers(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().extension() == ".tmp") out.push_back(entry.path().filename().string());
  return out;
}

// Sets an environment variable for one scope, then puts the old value back.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    ::setenv(name, value.c_str(), 1);
  }
  ~ScopedEnv() {
    if (old_)
      ::setenv(name_, old_->c_str(), 1);
    else
      ::unsetenv(name_);
  }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

// --- Reading back with the HDF5 C API --------------------------------------

struct Id {  // closes an HDF5 identifier at scope exit
  hid_t id;
  herr_t (*close)(hid_t);
  ~Id() {
    if (id >= 0) close(id);
  }
};

std::vector<double> read_doubles(hid_t file, const std::string& path,
                                 std::vector<hsize_t>* shape = nullptr) {
  Id dataset{H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose};
  if (dataset.id < 0) throw std::runtime_error("no dataset " + path);
  Id space{H5Dget_space(dataset.id), H5Sclose};
  std::vector<hsize_t> dims(static_cast<std::size_t>(H5Sget_simple_extent_ndims(space.id)));
  H5Sget_simple_extent_dims(space.id, dims.data(), nullptr);
  if (shape) *shape = dims;
  std::vector<double> out(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.id)));
  if (!out.empty() &&
      H5Dread(dataset.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw std::runtime_error("cannot read " + path);
  return out;
}

double read_double_attribute(hid_t file, const std::string& object, const char* name) {
  Id attribute{H5Aopen_by_name(file, object.c_str(), name, H5P_DEFAULT, H5P_DEFAULT), H5Aclose};
  if (attribute.id < 0) throw std::runtime_error("no attribute " + object + "@" + name);
  double value = 0.0;
  H5Aread(attribute.id, H5T_NATIVE_DOUBLE, &value);
  return value;
}

long long read_int_attribute(hid_t file, const std::string& object, const char* name) {
  Id attribute{H5Aopen_by_name(file, object.c_str(), name, H5P_DEFAULT, H5P_DEFAULT), H5Aclose};
  if (attribute.id < 0) throw std::runtime_error("no attribute " + object + "@" + name);
  long long value = 0;
  H5Aread(attribute.id, H5T_NATIVE_LLONG, &value);
  return value;
}

// Scalar or rank-1 variable-length string attribute.
std::vector<std::string> read_strings(hid_t file, const std::string& object, const char* name) {
  Id attribute{H5Aopen_by_name(file, object.c_str(), name, H5P_DEFAULT, H5P_DEFAULT), H5Aclose};
  if (attribute.id < 0) throw std::runtime_error("no attribute " + object + "@" + name);
  Id space{H5Aget_space(attribute.id), H5Sclose};
  const auto count = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.id));
  std::vector<char*> buffer(count);
  Id mem{H5Aget_type(attribute.id), H5Tclose};  // variable-length, UTF-8
  if (H5Tis_variable_str(mem.id) <= 0) throw std::runtime_error(object + "@" + name + ": not vlen");
  std::vector<std::string> out;
  if (count == 0) return out;
  if (H5Aread(attribute.id, mem.id, buffer.data()) < 0)
    throw std::runtime_error("cannot read " + object + "@" + name);
  for (char* s : buffer) out.emplace_back(s ? s : "");
  H5Dvlen_reclaim(mem.id, space.id, H5P_DEFAULT, buffer.data());
  return out;
}

class FitReport : public ::testing::Test {
 protected:
  void SetUp() override { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }
  const sootfit::test::ScratchDir scratch_{"report"};
  const fs::path& dir_ = scratch_.path();
};

// report.json: exactly the stable keys, the right values, null for NaN.
TEST_F(FitReport, JsonHasTheStableKeysAndValues) {
  const FitResult result = sample_result();
  const ReportPaths paths = write_fit_report(dir_.string(), result);
  EXPECT_EQ(paths.json, (dir_ / "report.json").string());
  const json j = json::parse(slurp(paths.json));
  EXPECT_EQ(j, report_json(result));

  EXPECT_EQ(keys_of(j), (std::set<std::string>{"parameters", "statistics", "warnings", "correlations",
                                               "features", "curves", "minima"}));
  EXPECT_EQ(keys_of(j["parameters"]),
            (std::set<std::string>{"contact.sliding.mu", "necks.bending.stiffness"}));
  const std::set<std::string> parameter_keys{"value", "stderr",      "ci95",     "initial",
                                             "lower", "upper",       "at_bound", "unit",
                                             "scale", "identifiable"};
  EXPECT_EQ(keys_of(j["parameters"]["contact.sliding.mu"]), parameter_keys);
  // A parameter the data do not determine has no value; the optimiser's last one is kept apart.
  std::set<std::string> unidentified_keys = parameter_keys;
  unidentified_keys.insert("last_value");
  EXPECT_EQ(keys_of(j["parameters"]["necks.bending.stiffness"]), unidentified_keys);

  const json& mu = j["parameters"]["contact.sliding.mu"];
  EXPECT_DOUBLE_EQ(mu["value"].get<double>(), 0.31234);
  EXPECT_DOUBLE_EQ(mu["stderr"].get<double>(), 0.015617);
  ASSERT_TRUE(mu["ci95"].is_array());
  ASSERT_EQ(mu["ci95"].size(), 2u);
  EXPECT_DOUBLE_EQ(mu["ci95"][0].get<double>(), 0.28173);
  EXPECT_DOUBLE_EQ(mu["ci95"][1].get<double>(), 0.34295);
  EXPECT_DOUBLE_EQ(mu["initial"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(mu["lower"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(mu["upper"].get<double>(), 1.0);
  EXPECT_EQ(mu["at_bound"], false);
  EXPECT_EQ(mu["unit"], "");
  EXPECT_EQ(mu["scale"], "linear");
  EXPECT_EQ(mu["identifiable"], true);

  const json& k = j["parameters"]["necks.bending.stiffness"];
  EXPECT_TRUE(k["value"].is_null());
  EXPECT_DOUBLE_EQ(k["last_value"].get<double>(), 2.5e-3);
  EXPECT_TRUE(k["stderr"].is_null());
  EXPECT_EQ(k["ci95"], json::array({nullptr, nullptr}));
  EXPECT_EQ(k["at_bound"], true);
  EXPECT_EQ(k["identifiable"], false);
  EXPECT_EQ(k["unit"], "N/m");
  EXPECT_EQ(k["scale"], "log");
  // Null in the object too, not only once printed.
  EXPECT_TRUE(report_json(result)["parameters"]["necks.bending.stiffness"]["stderr"].is_null());

  const json& s = j["statistics"];
  EXPECT_EQ(keys_of(s),
            (std::set<std::string>{"method", "residual", "n_evaluations", "n_forward_runs", "n_cached_runs", "n_data", "n_variables",
                                   "chi_square", "reduced_chi_square", "goodness_of_fit_p",
                                   "goodness_of_fit_note", "covariance_scaled", "covariance_scale", "intervals",
                                   "profile_runs", "aic", "bic", "wall_seconds", "termination", "complete"}));
  EXPECT_EQ(s["method"], "GN_DIRECT_L -> ceres");
  EXPECT_EQ(s["residual"], "pointwise");
  EXPECT_EQ(s["n_evaluations"], 30);
  EXPECT_EQ(s["n_data"], 50);
  EXPECT_EQ(s["n_variables"], 2);
  EXPECT_DOUBLE_EQ(s["chi_square"].get<double>(), 47.25);
  EXPECT_DOUBLE_EQ(s["reduced_chi_square"].get<double>(), 47.25 / 48.0);
  EXPECT_DOUBLE_EQ(s["aic"].get<double>(), 3.2107);
  EXPECT_DOUBLE_EQ(s["bic"].get<double>(), 7.0348);
  EXPECT_DOUBLE_EQ(s["wall_seconds"].get<double>(), 12.5);
  EXPECT_EQ(s["termination"], "ceres: function tolerance reached");
  EXPECT_EQ(s["complete"], true);

  EXPECT_EQ(j["warnings"], json::array({result.warnings[0]}));
  EXPECT_EQ(j["correlations"], json({{"contact.sliding.mu", {{"necks.bending.stiffness", 0.8}}},
                                     {"necks.bending.stiffness", {{"contact.sliding.mu", 0.8}}}}));
  EXPECT_EQ(j["features"], json::array());
  ASSERT_EQ(j["curves"].size(), 1u);
  EXPECT_EQ(keys_of(j["curves"][0]),
            (std::set<std::string>{"name", "sigma_N", "sigma_estimated", "n_points"}));
  EXPECT_EQ(j["curves"][0]["name"], "chain3_retract_01.csv");
  EXPECT_DOUBLE_EQ(j["curves"][0]["sigma_N"].get<double>(), kSigma);
  EXPECT_EQ(j["curves"][0]["sigma_estimated"], true);
  EXPECT_EQ(j["curves"][0]["n_points"], 50);
}

// Unknown statistics and unbounded sides are null; features are listed.
TEST_F(FitReport, JsonWritesNullForNonFiniteAndListsFeatures) {
  FitResult result = sample_result();
  result.statistics.aic = kUnknown;
  result.parameters[0].upper = std::numeric_limits<double>::infinity();
  result.correlation(0, 1) = result.correlation(1, 0) = kUnknown;
  result.features = {{"chain3_retract_01.csv", "max_pull_force_N", -1.5e-9, -1.45e-9, 0.1e-9}};
  const json j = report_json(result);
  EXPECT_TRUE(j["statistics"]["aic"].is_null());
  EXPECT_TRUE(j["parameters"]["contact.sliding.mu"]["upper"].is_null());
  EXPECT_EQ(j["correlations"], json::object());
  ASSERT_EQ(j["features"].size(), 1u);
  EXPECT_EQ(j["features"][0], json({{"curve", "chain3_retract_01.csv"},
                                    {"name", "max_pull_force_N"},
                                    {"measured", -1.5e-9},
                                    {"fitted", -1.45e-9},
                                    {"sigma", 0.1e-9}}));
  EXPECT_NE(j.dump().find("\"aic\":null"), std::string::npos);
}

// report.md: statistics, values with errors and percent, correlations, warnings, pictures.
TEST_F(FitReport, MarkdownHasTheLmfitSections) {
  const ReportPaths paths = write_fit_report(dir_.string(), sample_result());
  EXPECT_EQ(paths.markdown, (dir_ / "report.md").string());
  const std::string md = slurp(paths.markdown);
  for (const std::string& expected :
       {"# Fit report",
        "[[Fit Statistics]]",
        "| fitting method | `GN_DIRECT_L -> ceres` |",
        "| residual | pointwise |",
        "| function evals | 30 |",
        "| data points | 50 |",
        "| variables | 2 |",
        "| chi-square | 47.25 |",
        "| reduced chi-square | 0.98438 |",
        "| Akaike info crit | 3.2107 |",
        "| Bayesian info crit | 7.0348 |",
        "| wall time | 12.5 s |",
        "| termination | ceres: function tolerance reached |",
        "[[Variables]]",
        "0.31234 ± 0.015617 (5 %)",
        "[0.28173, 0.34295]",
        "[0, 1]",
        "not identifiable from these data",
        "**yes**",
        "N/m",
        "dimensionless",
        "[[Correlations]]",
        "C(contact.sliding.mu, necks.bending.stiffness) = +0.8000",
        "[[Warnings]]",
        "- necks.bending.stiffness is at its upper bound (2.5e-03 N/m)",
        "![",
        "](<fit.png>)",
        "](<convergence.png>)"})
    EXPECT_NE(md.find(expected), std::string::npos) << "missing: " << expected << "\n" << md;
  EXPECT_EQ(md.find("INCOMPLETE"), std::string::npos);
  EXPECT_EQ(md.find("[[Features]]"), std::string::npos);  // no features in this fit
  // The unidentifiable parameter shows no error.
  EXPECT_EQ(md.find("0.0025 ±"), std::string::npos) << md;
}

TEST_F(FitReport, MarkdownSortsCorrelationsAndShowsFeatures) {
  FitResult result = sample_result();
  ParameterResult third = result.parameters[0];
  third.name = "contact.rolling.mu";
  result.parameters.push_back(third);
  result.correlation = Eigen::MatrixXd::Identity(3, 3);
  result.correlation(0, 1) = result.correlation(1, 0) = 0.3;
  result.correlation(0, 2) = result.correlation(2, 0) = -0.95;
  result.correlation(1, 2) = result.correlation(2, 1) = 0.05;
  result.features = {{"chain3_retract_01.csv", "max_pull_force_N", -1.5e-9, -1.45e-9, 0.1e-9}};
  const std::string md = report_markdown(result, "fit.png", "convergence.png");
  const auto strong = md.find("C(contact.sliding.mu, contact.rolling.mu) = -0.9500");
  const auto weak = md.find("C(contact.sliding.mu, necks.bending.stiffness) = +0.3000");
  ASSERT_NE(strong, std::string::npos) << md;
  ASSERT_NE(weak, std::string::npos) << md;
  EXPECT_LT(strong, weak);
  EXPECT_EQ(md.find("C(necks.bending.stiffness, contact.rolling.mu)"), std::string::npos);
  EXPECT_NE(md.find("[[Features]]"), std::string::npos);
  EXPECT_NE(md.find("| `chain3_retract_01.csv` | `max_pull_force_N` | -1.5e-09 | -1.45e-09 | "
                    "1e-10 | 0.5 |"),
            std::string::npos)
      << md;
}

TEST_F(FitReport, IncompleteFitIsFlagged) {
  FitResult result = sample_result();
  result.statistics.complete = false;
  const std::string md = report_markdown(result, "fit.png", "convergence.png");
  EXPECT_NE(md.find("**INCOMPLETE: best point so far**"), std::string::npos) << md;
  EXPECT_EQ(report_json(result)["statistics"]["complete"], false);
  write_fit_report(dir_.string(), result);
  EXPECT_NE(slurp(dir_ / "report.md").find("**INCOMPLETE: best point so far**"), std::string::npos);
}

// report.h5 reads back with the HDF5 library.
// No object timestamps: the same result written twice, more than a second
// apart (the stamps' unit), gives byte-identical report.h5 files.
TEST_F(FitReport, Hdf5OfTheSameResultIsByteIdentical) {
  const FitResult result = sample_result();
  write_report_hdf5((dir_ / "first.h5").string(), result);
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  write_report_hdf5((dir_ / "second.h5").string(), result);
  EXPECT_EQ(slurp((dir_ / "first.h5").string()), slurp((dir_ / "second.h5").string()));
}

TEST_F(FitReport, Hdf5ReadsBack) {
  const FitResult result = sample_result();
  const ReportPaths paths = write_fit_report(dir_.string(), result);
  EXPECT_EQ(paths.hdf5, (dir_ / "report.h5").string());
  Id file{H5Fopen(paths.hdf5.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  ASSERT_GE(file.id, 0);

  std::vector<hsize_t> shape;
  EXPECT_EQ(read_doubles(file.id, "/history/chi_square", &shape), result.history_chi_square);
  EXPECT_EQ(shape, std::vector<hsize_t>{kHistory});
  const std::vector<double> history = read_doubles(file.id, "/history/parameters", &shape);
  EXPECT_EQ(shape, (std::vector<hsize_t>{kHistory, 2}));
  for (std::size_t k = 0; k < kHistory; ++k)
    for (std::size_t i = 0; i < 2; ++i)
      EXPECT_EQ(history[2 * k + i], result.history_parameters[k][i]);
  EXPECT_EQ(read_strings(file.id, "/history", "parameter_names"),
            (std::vector<std::string>{"contact.sliding.mu", "necks.bending.stiffness"}));

  const CurveComparison& c = result.curves[0];
  EXPECT_EQ(read_strings(file.id, "/curves/0", "name"), std::vector<std::string>{c.name});
  EXPECT_EQ(read_strings(file.id, "/curves/0", "axis_label"),
            std::vector<std::string>{"displacement_m"});
  EXPECT_EQ(read_double_attribute(file.id, "/curves/0", "sigma_N"), kSigma);
  EXPECT_EQ(read_doubles(file.id, "/curves/0/axis"), c.axis);
  EXPECT_EQ(read_doubles(file.id, "/curves/0/measured_N"), c.measured_N);
  EXPECT_EQ(read_doubles(file.id, "/curves/0/fitted_N"), c.fitted_N);
  EXPECT_EQ(read_doubles(file.id, "/curves/0/residual"), c.residual);
  EXPECT_EQ(read_strings(file.id, "/curves/0/axis", "unit"), std::vector<std::string>{"m"});
  EXPECT_EQ(read_strings(file.id, "/curves/0/measured_N", "unit"), std::vector<std::string>{"N"});

  EXPECT_EQ(read_strings(file.id, "/parameters", "names"),
            (std::vector<std::string>{"contact.sliding.mu", "necks.bending.stiffness"}));
  EXPECT_EQ(read_strings(file.id, "/parameters", "units"), (std::vector<std::string>{"", "N/m"}));
  const auto value = read_doubles(file.id, "/parameters/value");
  ASSERT_EQ(value.size(), 2u);
  EXPECT_EQ(value[0], 0.31234);
  EXPECT_EQ(value[1], 2.5e-3);
  const auto stderrs = read_doubles(file.id, "/parameters/stderr");
  ASSERT_EQ(stderrs.size(), 2u);
  EXPECT_EQ(stderrs[0], 0.015617);
  EXPECT_TRUE(std::isnan(stderrs[1]));
  EXPECT_EQ(read_doubles(file.id, "/parameters/initial"), (std::vector<double>{0.5, 1e-3}));
  EXPECT_EQ(read_doubles(file.id, "/parameters/lower"), (std::vector<double>{0.0, 1e-5}));
  EXPECT_EQ(read_doubles(file.id, "/parameters/upper"), (std::vector<double>{1.0, 2.5e-3}));
  EXPECT_EQ(read_doubles(file.id, "/parameters/correlation", &shape),
            (std::vector<double>{1.0, 0.8, 0.8, 1.0}));
  EXPECT_EQ(shape, (std::vector<hsize_t>{2, 2}));

  const FitStatistics& s = result.statistics;
  EXPECT_EQ(read_strings(file.id, "/statistics", "method"), std::vector<std::string>{s.method});
  EXPECT_EQ(read_strings(file.id, "/statistics", "termination"),
            std::vector<std::string>{s.termination});
  EXPECT_EQ(read_int_attribute(file.id, "/statistics", "n_evaluations"), 30);
  EXPECT_EQ(read_int_attribute(file.id, "/statistics", "n_data"), 50);
  EXPECT_EQ(read_int_attribute(file.id, "/statistics", "n_variables"), 2);
  EXPECT_EQ(read_int_attribute(file.id, "/statistics", "complete"), 1);
  EXPECT_EQ(read_double_attribute(file.id, "/statistics", "chi_square"), s.chi_square);
  EXPECT_EQ(read_double_attribute(file.id, "/statistics", "reduced_chi_square"),
            s.reduced_chi_square);
  EXPECT_EQ(read_double_attribute(file.id, "/statistics", "aic"), s.aic);
  EXPECT_EQ(read_double_attribute(file.id, "/statistics", "bic"), s.bic);
  EXPECT_EQ(read_double_attribute(file.id, "/statistics", "wall_seconds"), s.wall_seconds);
  EXPECT_EQ(read_strings(file.id, "/", "warnings"), result.warnings);
  EXPECT_EQ(read_strings(file.id, "/", "config"), std::vector<std::string>{result.config});
}

// fit.png and convergence.png are PNG images; nothing temporary is left anywhere.
TEST_F(FitReport, PlotsArePngAndNoTemporaryFilesRemain) {
  const fs::path scratch = dir_ / "system_tmp";
  fs::create_directories(scratch);
  const fs::path out = dir_ / "report";
  fs::create_directories(out);
  ReportPaths paths;
  {
    ScopedEnv tmpdir("TMPDIR", scratch.string());  // where gnuplot's input goes
    paths = write_fit_report(out.string(), sample_result());
  }
  EXPECT_EQ(paths.fit_plot, (out / "fit.png").string());
  EXPECT_EQ(paths.convergence_plot, (out / "convergence.png").string());
  EXPECT_TRUE(is_png(paths.fit_plot));
  EXPECT_TRUE(is_png(paths.convergence_plot));
  EXPECT_EQ(leftovers(out), std::vector<std::string>{});
  EXPECT_TRUE(fs::is_empty(scratch)) << "gnuplot's temporary folder was not removed";
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(out)) names.insert(entry.path().filename());
  EXPECT_EQ(names, (std::set<std::string>{"report.md", "report.json", "report.h5", "fit.png",
                                          "convergence.png"}));
  EXPECT_EQ(slurp(paths.markdown).find("not written"), std::string::npos);

  // Writing again replaces every file in place.
  write_fit_report(out.string(), sample_result());
  EXPECT_EQ(leftovers(out), std::vector<std::string>{});
  EXPECT_TRUE(is_png(paths.fit_plot));
}

// Without gnuplot the other files are still written and the Markdown says why.
TEST_F(FitReport, MissingGnuplotLeavesAWarningAndTheOtherFiles) {
  std::ofstream(dir_ / "fit.png") << "a plot of an earlier fit";
  const fs::path empty_path = dir_ / "no_programs";
  fs::create_directories(empty_path);
  ReportPaths paths;
  {
    ScopedEnv path("PATH", empty_path.string());
    paths = write_fit_report(dir_.string(), sample_result());
  }
  EXPECT_TRUE(paths.fit_plot.empty());
  EXPECT_TRUE(paths.convergence_plot.empty());
  EXPECT_FALSE(fs::exists(dir_ / "fit.png")) << "a stale plot would show another fit";
  EXPECT_FALSE(fs::exists(dir_ / "convergence.png"));
  EXPECT_TRUE(fs::exists(paths.json));
  EXPECT_TRUE(fs::exists(paths.hdf5));
  const std::string md = slurp(paths.markdown);
  EXPECT_NE(md.find("plot fit.png not written: gnuplot was not found"), std::string::npos) << md;
  EXPECT_NE(md.find("plot convergence.png not written"), std::string::npos) << md;
  EXPECT_EQ(md.find("](<fit.png>)"), std::string::npos) << md;
  // report.json keeps the fit's own warnings only.
  EXPECT_EQ(json::parse(slurp(paths.json))["warnings"].size(), 1u);
  EXPECT_EQ(leftovers(dir_), std::vector<std::string>{});
}

TEST_F(FitReport, MissingDirectoryThrowsNamingIt) {
  const std::string missing = (dir_ / "does" / "not" / "exist").string();
  try {
    write_fit_report(missing, sample_result());
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(missing));
}

TEST_F(FitReport, InconsistentResultIsRejectedBeforeWriting) {
  FitResult result = sample_result();
  result.history_parameters.pop_back();
  EXPECT_THROW(write_fit_report(dir_.string(), result), std::invalid_argument);
  result = sample_result();
  result.curves[0].fitted_N.pop_back();
  EXPECT_THROW(write_fit_report(dir_.string(), result), std::invalid_argument);
  result = sample_result();
  result.correlation = Eigen::MatrixXd::Identity(3, 3);
  EXPECT_THROW(write_fit_report(dir_.string(), result), std::invalid_argument);
  result = sample_result();
  result.parameters[1].name = result.parameters[0].name;
  EXPECT_THROW(write_fit_report(dir_.string(), result), std::invalid_argument);
  EXPECT_TRUE(fs::is_empty(dir_));
}

// An interrupted re-run (incomplete result, no curves simulated again) into
// a folder with a complete report: the complete set moves to report.previous/
// whole, and the new set has no fit.png of the earlier run beside it.
TEST_F(FitReport, IncompleteReportKeepsTheCompleteOneInReportPrevious) {
  const FitResult complete = sample_result();
  write_fit_report(dir_.string(), complete);
  const std::string complete_json = slurp(dir_ / "report.json"), complete_md = slurp(dir_ / "report.md");
  ASSERT_TRUE(fs::exists(dir_ / "fit.png"));

  FitResult interrupted = sample_result();
  interrupted.statistics.complete = false;
  interrupted.statistics.termination = "interrupted: best point so far";
  interrupted.curves.clear();
  const ReportPaths paths = write_fit_report(dir_.string(), interrupted);
  EXPECT_TRUE(paths.fit_plot.empty());
  EXPECT_FALSE(fs::exists(dir_ / "fit.png")) << "the earlier run's plot beside the new report";
  EXPECT_EQ(json::parse(slurp(dir_ / "report.json"))["statistics"]["complete"], false);

  const fs::path previous = dir_ / "report.previous";
  EXPECT_EQ(slurp(previous / "report.json"), complete_json);
  EXPECT_EQ(slurp(previous / "report.md"), complete_md);
  EXPECT_TRUE(is_png(previous / "fit.png"));
  EXPECT_TRUE(fs::exists(previous / "report.h5"));
  EXPECT_EQ(leftovers(dir_), std::vector<std::string>{});

  // A second incomplete run keeps the complete one, not the first incomplete one.
  write_fit_report(dir_.string(), interrupted);
  EXPECT_EQ(slurp(previous / "report.json"), complete_json);
}

}  // namespace
