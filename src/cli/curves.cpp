// sootfit curves FILE... [-o DIR]: lists every curve of the instrument files
// with its metadata and segments, says which cannot be fitted, and with -o
// writes one CSV and one quick-look PNG per curve and DIR/curves.json.
// Every file is read before anything is written: bad input writes nothing.
#include <charconv>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "checks.hpp"
#include "commands.hpp"
#include "sootfit/core/atomic_file.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/fit/quicklook_plot.hpp"
#include "sootfit/io/instrument/instrument_curve.hpp"
#include "sootfit/io/instrument/preprocess.hpp"

namespace sootfit::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct CurvesOptions {
  std::vector<std::string> files;
  std::string out_dir;
  std::optional<double> spring_constant_N_m;
  std::optional<double> sensitivity_m_V;
  bool no_plots = false;
};

struct Entry {
  io::InstrumentCurve curve;
  io::CurveAnalysis analysis;
  std::string stem;  // <file stem>_<curve index>
};

std::string num(double v) {
  char buffer[32];
  return {buffer, std::to_chars(buffer, buffer + sizeof buffer, v).ptr};
}

json calibration_json(const io::Calibration& c) {
  return c.value ? json{{"value", *c.value}, {"source", c.source}} : json{{"value", nullptr}, {"source", "missing"}};
}

std::string calibration_text(const io::Calibration& c, const std::string& unit) {
  return c.value ? num(*c.value) + " " + unit + " (" + c.source + ")" : "missing";
}

// The CSV columns the curve gives, in the fixed order, with their values.
std::vector<std::pair<std::string, const std::vector<double>*>> csv_columns(const io::InstrumentCurve& c) {
  std::vector<std::pair<std::string, const std::vector<double>*>> out;
  for (const auto& [name, column] : {std::pair{"time_s", &c.time_s}, {"height_piezo_m", &c.height_piezo_m},
                                     {"height_measured_m", &c.height_measured_m}, {"deflection_m", &c.deflection_m},
                                     {"force_N", &c.force_N}})
    if (column->size() == c.points() && !column->empty()) out.emplace_back(name, column);
  return out;
}

void write_csv(const std::string& path, const io::InstrumentCurve& c) {
  const auto columns = csv_columns(c);
  write_file_atomic(path, [&](std::ostream& out) {
    for (const auto& [name, column] : columns) out << name << ',';
    out << "segment\n";
    for (std::size_t i = 0; i < c.points(); ++i) {
      for (const auto& [name, column] : columns) out << num((*column)[i]) << ',';
      out << c.segment[i] << '\n';
    }
  });
}

json curve_json(const Entry& e, const std::string& csv, const std::string& png) {
  const io::InstrumentCurve& c = e.curve;
  const io::CurveAnalysis& a = e.analysis;
  json segments = json::array();
  for (std::size_t s = 0; s < c.segments.size(); ++s) {
    const auto& seg = c.segments[s];
    segments.push_back({{"index", s},
                        {"name", seg.name},
                        {"first_point", seg.begin},
                        {"points", seg.end - seg.begin},
                        {"duration_s", seg.duration_s ? json(*seg.duration_s) : json(nullptr)},
                        {"speed_m_s", seg.speed_m_s ? json(*seg.speed_m_s) : json(nullptr)}});
  }
  json metadata = json::object();
  for (const auto& [key, value] : c.metadata) metadata[key] = value;
  json columns = json::array();
  for (const auto& [name, column] : csv_columns(c)) columns.push_back(name);
  columns.push_back("segment");
  json j = {{"source_file", c.file},
            {"format", c.format},
            {"index", c.index},
            {"points", c.points()},
            {"segments", segments},
            {"spring_constant_N_m", calibration_json(c.spring_constant_N_m)},
            {"sensitivity_m_V", calibration_json(c.sensitivity_m_V)},
            {"deflection_signal_unit", c.signal_unit},
            {"metadata", metadata},
            {"columns", columns},
            {"fittable", a.problems.empty()},
            {"problems", a.problems}};
  j["baseline"] = a.baseline.fitted
                      ? json{{"method", io::kBaselineMethod},   {"axis", a.height_column},
                             {"offset_N", a.baseline.offset_N}, {"slope_N_m", a.baseline.slope_N_m},
                             {"first_point", a.baseline.begin}, {"last_point", a.baseline.end - 1},
                             {"from_height_m", a.baseline.from_m}, {"to_height_m", a.baseline.to_m},
                             {"noise_N", a.baseline.noise_N}}
                      : json(nullptr);
  j["contact_point"] = a.contact.found ? json{{"method", io::kContactMethod},
                                              {"index", a.contact.index},
                                              {"height_m", a.contact.height_m},
                                              {"force_N", a.contact.force_N}}
                                       : json(nullptr);
  if (!csv.empty()) j["csv"] = csv;
  if (!png.empty()) j["png"] = png;
  return j;
}

void print_entry(const Entry& e) {
  const io::InstrumentCurve& c = e.curve;
  std::cout << c.file << " curve " << c.index << ": " << c.format << ", " << c.points() << " points\n";
  for (std::size_t s = 0; s < c.segments.size(); ++s) {
    const auto& seg = c.segments[s];
    std::cout << "  segment " << s << " " << seg.name << ": " << seg.end - seg.begin << " points";
    if (seg.duration_s) std::cout << ", " << num(*seg.duration_s) << " s";
    if (seg.speed_m_s) std::cout << ", " << num(*seg.speed_m_s) << " m/s";
    std::cout << "\n";
  }
  std::cout << "  spring constant " << calibration_text(c.spring_constant_N_m, "N/m") << ", sensitivity "
            << calibration_text(c.sensitivity_m_V, "m/" + c.signal_unit) << "\n";
  for (const auto& [key, value] : c.metadata) std::cout << "  " << key << ": " << value << "\n";
  const io::CurveAnalysis& a = e.analysis;
  if (a.baseline.fitted)
    std::cout << "  baseline: " << num(a.baseline.offset_N) << " N + " << num(a.baseline.slope_N_m)
              << " N/m x height, fitted on points " << a.baseline.begin << "-" << a.baseline.end - 1 << " ("
              << a.height_column << " " << num(a.baseline.from_m) << " to " << num(a.baseline.to_m) << " m)\n";
  if (a.contact.found)
    std::cout << "  contact point: point " << a.contact.index << ", " << a.height_column << " "
              << num(a.contact.height_m) << " m\n";
  if (a.problems.empty()) std::cout << "  can be fitted\n";
  for (const std::string& p : a.problems) std::cout << "  cannot be fitted: " << p << "\n";
}

fit::QuickLook quicklook(const Entry& e) {
  const io::InstrumentCurve& c = e.curve;
  fit::QuickLook q;
  q.title = fs::path(c.file).filename().string() + ", curve " + std::to_string(c.index);
  q.height_m = io::default_height(c);
  const bool force = !c.force_N.empty();
  q.y = force ? c.force_N : !c.deflection_m.empty() ? c.deflection_m : c.signal;
  q.y_label = force ? "force (nN)" : !c.deflection_m.empty() ? "deflection (nm)" : "deflection signal (" + c.signal_unit + ")";
  q.y_factor = force || !c.deflection_m.empty() ? 1e9 : 1.0;
  q.segment = c.segment;
  for (const auto& s : c.segments) q.segment_names.push_back(s.name);
  const io::CurveAnalysis& a = e.analysis;
  if (a.baseline.fitted) {
    q.baseline_offset = a.baseline.offset_N;
    q.baseline_slope = a.baseline.slope_N_m;
    q.baseline_from_m = a.baseline.from_m;
    q.baseline_to_m = a.baseline.to_m;
  }
  if (a.contact.found) q.contact = std::pair{a.contact.height_m, a.contact.force_N};
  return q;
}

int run_curves(const CurvesOptions& o) {
  io::CalibrationOverrides overrides;
  overrides.spring_constant_N_m = o.spring_constant_N_m;
  overrides.sensitivity_m_V = o.sensitivity_m_V;
  overrides.source = "command line";
  check_calibration_option("--spring-constant", o.spring_constant_N_m);
  check_calibration_option("--sensitivity", o.sensitivity_m_V);
  std::vector<Entry> entries;
  for (const std::string& file : o.files)
    for (io::InstrumentCurve& c : io::read_instrument_file(file, overrides)) {
      Entry e{std::move(c), {}, ""};
      e.analysis = io::analyse_curve(e.curve);
      e.stem = fs::path(file).stem().string() + "_" + std::to_string(e.curve.index);
      entries.push_back(std::move(e));
    }
  for (const Entry& e : entries) print_entry(e);
  if (o.out_dir.empty()) return 0;
  create_output_folder(o.out_dir);
  json all = json::array();
  for (const Entry& e : entries) {
    const std::string csv = e.stem + ".csv";
    write_csv((fs::path(o.out_dir) / csv).string(), e.curve);
    std::string png;
    if (!o.no_plots) {
      try {
        fit::write_quicklook_plot((fs::path(o.out_dir) / (e.stem + ".png")).string(), quicklook(e));
        png = e.stem + ".png";
      } catch (const std::runtime_error& err) {
        std::cerr << "warning: no quick-look plot of " << e.stem << ": " << err.what() << "\n";
      }
    }
    all.push_back(curve_json(e, csv, png));
  }
  const json document = {{"description", "sootfit curves: the curves of instrument files, SI units"}, {"curves", all}};
  write_file_atomic((fs::path(o.out_dir) / "curves.json").string(),
                    document.dump(2, ' ', false, json::error_handler_t::replace) + "\n");
  std::cout << "curves: " << entries.size() << " curves written to " << o.out_dir << "\n";
  return 0;
}

}  // namespace

Command add_curves(CLI::App& app) {
  auto o = std::make_shared<CurvesOptions>();
  CLI::App* sub = app.add_subcommand("curves", "List (and with -o convert) the force curves of AFM instrument files");
  sub->add_option("files", o->files, "Instrument files: " + io::instrument_formats())->required();
  sub->add_option("-o,--out", o->out_dir, "Folder for <file stem>_<curve index>.csv and .png, and curves.json");
  sub->add_option("--spring-constant", o->spring_constant_N_m, "Spring constant to use instead of the file's, N/m");
  sub->add_option("--sensitivity", o->sensitivity_m_V, "Sensitivity (InvOLS) to use instead of the file's, m/V (NT-MDT: m/A)");
  sub->add_flag("--no-plots", o->no_plots, "No quick-look PNGs");
  return [sub, o]() { return sub->parsed() ? run_curves(*o) : -1; };
}

}  // namespace sootfit::cli
