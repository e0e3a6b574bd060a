// fit.png and convergence.png, drawn by gnuplot.
//
// The data and the script go to a fresh folder under the system's temporary
// directory (removed afterwards); gnuplot writes a unique temporary file beside
// the target (atomic_file.hpp), which is checked
// (PNG signature) and renamed onto the target. The script picks the pngcairo
// terminal when this gnuplot has it, else the libgd png terminal.
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "sootfit/core/atomic_file.hpp"
#include "sootfit/fit/goodness_of_fit.hpp"
#include "sootfit/fit/quicklook_plot.hpp"
#include "sootfit/fit/report.hpp"

namespace sootfit::fit {
namespace {

namespace fs = std::filesystem;

// Shortest round-trip text, independent of the C locale; "?" (gnuplot's
// missing value, set in every script) for NaN and infinities.
std::string data(double value) {
  if (!std::isfinite(value)) return "?";
  char buffer[32];
  return {buffer, std::to_chars(buffer, buffer + sizeof buffer, value).ptr};
}

// %.<precision>g for labels.
std::string label_number(double value, int precision = 4) {
  if (std::isnan(value)) return "n/a";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buffer[64];
  return {buffer, std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general,
                                precision)
                      .ptr};
}

// A gnuplot single-quoted string: no escapes inside, a quote is doubled.
std::string gp_string(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    if (c == '\n' || c == '\r') {
      out += ' ';
      continue;
    }
    out += c;
    if (c == '\'') out += '\'';
  }
  return out + "'";
}

// A POSIX shell single-quoted word.
std::string shell_word(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    if (c == '\'')
      out += "'\\''";
    else
      out += c;
  }
  return out + "'";
}

// A folder of its own under the temporary directory, removed with everything
// in it when this goes out of scope.
class ScratchFolder {
 public:
  ScratchFolder() {
    std::string pattern = (fs::temp_directory_path() / "sootfit-report-XXXXXX").string();
    if (!::mkdtemp(pattern.data()))
      throw std::runtime_error("cannot create a temporary folder for gnuplot in " +
                               fs::temp_directory_path().string());
    path_ = pattern;
  }
  ScratchFolder(const ScratchFolder&) = delete;
  ScratchFolder& operator=(const ScratchFolder&) = delete;
  ~ScratchFolder() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw std::runtime_error("cannot write the gnuplot input " + path);
}

// The script's opening: terminal, size, output, and the strings that differ
// between the cairo terminal (UTF-8: µ, σ, χ²) and the plain libgd one.
std::string preamble(const std::string& output, int width, int height) {
  const std::string size = std::to_string(width) + "," + std::to_string(height);
  return "set encoding utf8\n"
         "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
         "  set terminal pngcairo size " +
         size +
         " enhanced font 'Sans,11'\n"
         "  micro = 'µ'; sigma = 'σ'; chi2 = 'χ²'\n"
         "} else {\n"
         "  set terminal png size " +
         size +
         " enhanced\n"
         "  micro = 'u'; sigma = 'sigma'; chi2 = 'chi-square'\n"
         "}\n"
         "set output " +
         gp_string(output) +
         "\n"
         "set datafile missing '?'\n"
         "set grid lc rgb '#dddddd'\n";
}

// Runs gnuplot on the script, then checks the PNG it wrote into png_tmp.
void run_gnuplot(const ScratchFolder& scratch, const std::string& script, const std::string& png_tmp) {
  const std::string script_path = scratch.file("plot.gp");
  const std::string log_path = scratch.file("gnuplot.log");
  write_text(script_path, script + "unset output\n");
  const std::string command =
      "gnuplot " + shell_word(script_path) + " </dev/null >/dev/null 2>" + shell_word(log_path);
  const int status = std::system(command.c_str());
  const auto discard = [&] {
    std::error_code ignored;
    fs::remove(png_tmp, ignored);
  };
  if (status != 0) {
    discard();
    if (status == -1) throw std::runtime_error("cannot start a shell to run gnuplot");
    if (WIFEXITED(status) && WEXITSTATUS(status) == 127)
      throw std::runtime_error("gnuplot was not found on PATH (install gnuplot-nox)");
    // The last lines gnuplot wrote say what went wrong.
    std::ifstream log(log_path);
    std::vector<std::string> lines;
    for (std::string line; std::getline(log, line);)
      if (line.find_first_not_of(" \t^") != std::string::npos) lines.push_back(line);
    std::string tail;
    for (std::size_t i = lines.size() > 3 ? lines.size() - 3 : 0; i < lines.size(); ++i)
      tail += (tail.empty() ? "" : " / ") + lines[i];
    throw std::runtime_error("gnuplot failed (exit status " +
                             std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : status) +
                             ")" + (tail.empty() ? "" : ": " + tail));
  }
  std::array<char, 8> head{};
  {
    std::ifstream png(png_tmp, std::ios::binary);
    png.read(head.data(), head.size());
    if (png.gcount() != static_cast<std::streamsize>(head.size())) head.fill(0);
  }
  static constexpr std::array<char, 8> kSignature{'\x89', 'P', 'N', 'G', '\r', '\n', '\x1a', '\n'};
  if (head != kSignature) {
    discard();
    throw std::runtime_error("gnuplot ran but did not write a PNG image to " + png_tmp);
  }
}

// How an axis label is shown: "displacement_m" is plotted in µm, "time_s" in ns.
struct AxisScale {
  std::string label;  // gnuplot string expression
  double factor = 1.0;
};

AxisScale axis_scale(const std::string& axis_label) {
  const auto cut = axis_label.rfind('_');
  std::string quantity = cut == std::string::npos ? axis_label : axis_label.substr(0, cut);
  const std::string suffix = cut == std::string::npos ? "" : axis_label.substr(cut + 1);
  std::replace(quantity.begin(), quantity.end(), '_', ' ');
  if (quantity.empty()) quantity = "axis";
  if (suffix == "m") return {gp_string(quantity + " (") + ".micro." + gp_string("m)"), 1e6};
  if (suffix == "s") return {gp_string(quantity + " (ns)"), 1e9};
  return {gp_string(axis_label.empty() ? "axis" : axis_label), 1.0};
}

// The largest of 1, 2, 5 times a power of ten that is at most value (> 0).
double nice_step(double value) {
  const double decade = std::pow(10.0, std::floor(std::log10(value)));
  for (double m : {5.0, 2.0, 1.0})
    if (m * decade <= value) return m * decade;
  return decade;
}

// Labelled ticks for a log axis from lo to hi (> 0): gnuplot labels only the
// decades, which leaves a range of less than a few decades with one label or none.
std::string log_tics(double lo, double hi) {
  const double decades = std::log10(hi / lo);
  if (decades >= 3.0) return "";
  const std::vector<double> mantissas = decades >= 1.0
                                            ? std::vector<double>{1, 2, 5}
                                            : std::vector<double>{1, 2, 3, 4, 5, 6, 7, 8, 9};
  std::string tics;
  for (double decade = std::pow(10.0, std::floor(std::log10(lo))); decade <= hi; decade *= 10.0)
    for (double m : mantissas) {
      const double tic = m * decade;
      if (tic >= lo && tic <= hi) tics += (tics.empty() ? "" : ", ") + label_number(tic, 6);
    }
  return tics.empty() ? "" : "set ytics (" + tics + ")\n";
}

// A second title line (gnuplot string expression) for a fit that did not finish.
std::string incomplete_line(const FitResult& result) {
  return result.statistics.complete ? "" : ".\"\\n\".'INCOMPLETE: best point so far'";
}

// Grey boxes over the measured axis the model does not cover (its end force
// is compared there), with a label.
std::string uncovered_shading(const CurveComparison& c, double factor, double lo, double hi) {
  std::string out;
  int tag = 20;
  const auto box = [&](double from, double to) {
    if (!(to > from)) return;
    out += "set object " + std::to_string(tag) + " rect from " + data(from) + ", graph 0 to " + data(to) +
           ", graph 1 fc rgb '#e8e8e8' fs solid 1.0 noborder behind\n";
    out += "set label " + std::to_string(tag) + " 'not simulated' at " + data(0.5 * (from + to)) +
           ", graph 0.05 center font ',9' tc rgb '#777777'\n";
    ++tag;
  };
  if (std::isfinite(c.covered_from)) box(lo, std::min(hi, c.covered_from * factor));
  if (std::isfinite(c.covered_to)) box(std::max(lo, c.covered_to * factor), hi);
  return out;
}

// The feature marks of a features fit: one row per mark, "x force_nN kind"
// with kind 0 = measured rupture, 1 = fitted rupture, 2 = measured
// detachment end points. Returns false when there is nothing to mark.
bool write_marks(const std::string& path, const CurveComparison& c, double factor) {
  std::string rows;
  const auto mark = [&](const std::vector<double>& force, std::size_t i, int kind) {
    if (i < c.axis.size()) rows += data(c.axis[i] * factor) + ' ' + data(force[i] * 1e9) + ' ' + std::to_string(kind) + '\n';
  };
  for (const FeatureMarks::Rupture& r : c.measured_marks.ruptures) mark(c.measured_N, r.low, 0);
  for (const FeatureMarks::Rupture& r : c.fitted_marks.ruptures) mark(c.fitted_N, r.low, 1);
  if (c.measured_marks.pulls) {
    mark(c.measured_N, c.measured_marks.detachment_first, 2);
    mark(c.measured_N, c.measured_marks.detachment_last, 2);
  }
  if (rows.empty()) return false;
  write_text(path, rows);
  return true;
}

std::string feature_plot(const std::string& marks_path) {
  return ", \\\n     " + gp_string(marks_path) +
         " using 1:($3 == 0 ? $2 : 1/0) with points pt 9 ps 1.6 lc rgb '#1f77b4' title 'measured rupture', \\\n"
         "     '' using 1:($3 == 1 ? $2 : 1/0) with points pt 8 ps 1.6 lw 2 lc rgb '#d62728' title 'fitted rupture', \\\n"
         "     '' using 1:($3 == 2 ? $2 : 1/0) with impulses dt 2 lc rgb '#2ca02c' title 'detachment (measured)'";
}

// Layout of fit.png, in pixels from the top.
constexpr int kWidth = 1000;
constexpr int kTitle = 50;  // the figure's title (one line more when incomplete)
constexpr int kTitleLine = 20;
constexpr int kPanelGap = 45;   // above each curve: its name and the key
constexpr int kMain = 300;      // measured and fitted force
constexpr int kSplit = 10;      // between the two, so their tick labels stay apart
constexpr int kResidual = 120;  // residual, sharing the x axis
constexpr int kBelow = 65;      // tick labels and x label
constexpr int kBlock = kPanelGap + kMain + kSplit + kResidual + kBelow;

}  // namespace

std::string stage_fit_plot(const std::string& png_path, const FitResult& result) {
  check_report_input(result);
  if (result.curves.empty()) throw std::runtime_error("the result has no curves to plot");
  ScratchFolder scratch;
  const std::string png_tmp = create_temporary_file(png_path);
  const int title = kTitle + (result.statistics.complete ? 0 : kTitleLine);
  const int height = title + kBlock * static_cast<int>(result.curves.size());
  const auto screen_y = [&](int pixels_from_top) {
    return label_number(1.0 - static_cast<double>(pixels_from_top) / height, 6);
  };

  std::ostringstream gp;
  gp << preamble(png_tmp, kWidth, height);
  std::string heading = "Measured and fitted force";
  if (!result.config.empty()) heading += ": " + fs::path(result.config).filename().string();
  gp << "set multiplot title " << gp_string(heading) << ".'   ('.chi2." << gp_string(" = ") << "."
     << gp_string(label_number(result.statistics.chi_square) + ", reduced " +
                  label_number(result.statistics.reduced_chi_square) + ", p " +
                  p_value_text(result.statistics.goodness_of_fit_p) + ")")
     << incomplete_line(result) << " noenhanced font ',13'\n"
     << "set lmargin at screen 0.1\nset rmargin at screen 0.97\n";

  for (std::size_t k = 0; k < result.curves.size(); ++k) {
    const CurveComparison& c = result.curves[k];
    const AxisScale axis = axis_scale(c.axis_label);
    const std::string data_path = scratch.file("curve" + std::to_string(k) + ".dat");
    std::string rows = "# axis(scaled) measured_nN fitted_nN residual_sigma\n";
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    double residual_max = 0.0;
    bool any_force = false;
    for (std::size_t i = 0; i < c.axis.size(); ++i) {
      const double x = c.axis[i] * axis.factor;
      if (std::isfinite(x)) lo = std::min(lo, x), hi = std::max(hi, x);
      any_force = any_force || std::isfinite(c.measured_N[i]) || std::isfinite(c.fitted_N[i]);
      if (std::isfinite(c.residual[i]))
        residual_max = std::max(residual_max, std::abs(c.residual[i]));
      rows += data(x) + ' ' + data(c.measured_N[i] * 1e9) + ' ' + data(c.fitted_N[i] * 1e9) + ' ' +
              data(c.residual[i]) + '\n';
    }
    write_text(data_path, rows);
    const bool plottable = lo < hi && any_force;

    const int top = title + kBlock * static_cast<int>(k) + kPanelGap;
    std::string name = c.name.empty() ? "curve " + std::to_string(k + 1) : c.name;
    const std::string sigma_text = std::isfinite(c.sigma_N)
                                       ? " = " + label_number(c.sigma_N * 1e9) + " nN" +
                                             (c.sigma_estimated ? " (estimated)" : "")
                                       : " unknown";

    // Main panel: its name at the top left, the key at the top right.
    gp << "unset label\nunset arrow\n"
       << "set label 1 " << gp_string(name) << ".'     '.sigma." << gp_string(sigma_text)
       << " at screen 0.1, screen " << screen_y(top - 12) << " left noenhanced font ',12'\n"
       << "set tmargin at screen " << screen_y(top) << "\n"
       << "set bmargin at screen " << screen_y(top + kMain) << "\n"
       << "set key inside top right vertical samplen 2 width 1 opaque box noenhanced\n"
       << "set format x ''\nunset xlabel\nset format y '%g'\n"
       << "set ylabel 'force (nN)'\nset autoscale y\n";
    const std::string marks_path = scratch.file("marks" + std::to_string(k) + ".dat");
    const bool marked = c.features && write_marks(marks_path, c, axis.factor);
    if (plottable)
      gp << "set xrange [" << data(lo) << ":" << data(hi) << "]\n"
         << uncovered_shading(c, axis.factor, lo, hi)
         << "set offsets 0, 0, graph 0.05, graph 0.05\n"
         << "plot " << gp_string(data_path)
         << " using 1:2 with points pt 7 ps 0.5 lc rgb '#1f77b4' title 'measured', \\\n"
         << "     '' using 1:3 with lines lw 2 lc rgb '#d62728' title 'fitted'"
         << (marked ? feature_plot(marks_path) : "") << "\n"
         << "unset object\n";
    else
      gp << "set xrange [0:1]\nset yrange [0:1]\nunset key\n"
         << "set label 2 'no finite data points' at graph 0.5, graph 0.5 center\n"
         << "plot -1 notitle\nset autoscale y\nset key\n";

    // Residual panel below, on the same x axis: symmetric about zero, few ticks.
    const double reach = std::max(1.0, 1.1 * residual_max);
    gp << "unset label\nunset key\nset offsets 0, 0, 0, 0\n"
       << "set tmargin at screen " << screen_y(top + kMain + kSplit) << "\n"
       << "set bmargin at screen " << screen_y(top + kMain + kSplit + kResidual) << "\n"
       << "set format x '%g'\nset xlabel " << axis.label << " noenhanced\n"
       << "set ylabel 'residual / '.sigma\n";
    if (plottable)
      gp << "set yrange [" << data(-reach) << ":" << data(reach) << "]\nset ytics "
         << data(nice_step(reach / 1.5)) << "\nplot " << gp_string(data_path)
         << " using 1:4 with points pt 7 ps 0.4 lc rgb '#444444' notitle, \\\n"
         << "     0 with lines dt 2 lc rgb '#d62728' notitle\n";
    else
      gp << "set yrange [-1:1]\nplot -2 notitle\n";
    gp << "set key\nset autoscale y\nset ytics autofreq\n";
  }
  gp << "unset multiplot\n";
  run_gnuplot(scratch, gp.str(), png_tmp);
  return png_tmp;
}

std::string stage_convergence_plot(const std::string& png_path, const FitResult& result) {
  check_report_input(result);
  const std::vector<double>& chi2 = result.history_chi_square;
  std::string rows = "# evaluation chi_square best_so_far\n";
  double best = std::numeric_limits<double>::infinity(), worst = 0.0;
  std::size_t best_at = 0;
  for (std::size_t k = 0; k < chi2.size(); ++k) {
    const bool usable = std::isfinite(chi2[k]) && chi2[k] > 0.0;  // log scale
    if (usable && chi2[k] < best) best = chi2[k], best_at = k + 1;
    if (usable) worst = std::max(worst, chi2[k]);
    rows += std::to_string(k + 1) + ' ' + (usable ? data(chi2[k]) : "?") + ' ' +
            (std::isfinite(best) ? data(best) : "?") + '\n';
  }
  if (chi2.empty()) throw std::runtime_error("the result has no evaluation history to plot");
  if (!std::isfinite(best))
    throw std::runtime_error("no evaluation has a positive, finite chi-square to plot");

  // The point the report gives (with a robust loss, or after profile runs
  // that went lower, it is not the lowest chi-square of the history).
  const long reported = result.reported_evaluation;
  if (reported >= 0 && static_cast<std::size_t>(reported) < chi2.size() && std::isfinite(chi2[static_cast<std::size_t>(reported)]) &&
      chi2[static_cast<std::size_t>(reported)] > 0.0) {
    best = chi2[static_cast<std::size_t>(reported)];
    best_at = static_cast<std::size_t>(reported) + 1;
  }

  ScratchFolder scratch;
  const std::string data_path = scratch.file("history.dat");
  write_text(data_path, rows);
  const std::string png_tmp = create_temporary_file(png_path);
  const double y_lo = best / 1.5, y_hi = worst * 1.5;
  // Each stage starts at a dotted line, its name at the top.
  std::string stage_marks;
  int tag = 10;
  for (const FitResult::Stage& stage : result.stages) {
    const std::string x = data(static_cast<double>(stage.first_evaluation) + 0.5);
    stage_marks += "set arrow " + std::to_string(tag) + " from " + x + ", graph 0 to " + x +
                   ", graph 1 nohead dt 3 lc rgb '#888888'\n";
    // A stage starting near the right edge is named to the left of its line.
    const bool late = static_cast<double>(stage.first_evaluation) > 0.8 * static_cast<double>(chi2.size());
    stage_marks += "set label " + std::to_string(tag) + " " + gp_string(stage.name) + " at " + x + ", graph 0.97 " +
                   (late ? "right offset -0.4, 0" : "left offset 0.4, 0") + " font ',10' noenhanced\n";
    ++tag;
  }
  std::ostringstream gp;
  gp << preamble(png_tmp, 1000, 600) << "set title 'Convergence: '.chi2."
     << gp_string(" of each forward evaluation; reported point " + label_number(best, 5) + " at evaluation " +
                  std::to_string(best_at) + " of " + std::to_string(chi2.size()))
     << incomplete_line(result) << " noenhanced font ',13'\n"
     << "set xlabel 'forward evaluation'\n"
     << "set ylabel chi2.' (dimensionless, log scale)'\n"
     << "set logscale y\nset format y '%g'\nset mytics 10\n"
     << log_tics(y_lo, y_hi) << "set xrange ["
     << (chi2.size() > 1 ? "1:" + std::to_string(chi2.size()) : "0:2") << "]\n"
     << "set yrange [" << data(y_lo) << ":" << data(y_hi) << "]\n"
     << "set key bottom left box opaque noenhanced\n" << stage_marks
     << "plot " << gp_string(data_path)
     << " using 1:2 with points pt 7 ps 0.6 lc rgb '#1f77b4' title 'each evaluation', \\\n"
     << "     '' using 1:3 with steps lw 2 lc rgb '#d62728' title 'best so far', \\\n"
     << "     '-' using 1:2 with points pt 6 ps 2 lw 2 lc rgb '#000000' title 'reported point'\n"
     << best_at << ' ' << data(best) << "\ne\n";
  run_gnuplot(scratch, gp.str(), png_tmp);
  return png_tmp;
}

std::string stage_ensemble_plot(const std::string& png_path, const FitResult& result) {
  const EnsembleResult& e = result.ensemble;
  if (!e.enabled || e.features.empty()) throw std::runtime_error("the result has no ensemble features to plot");
  // The features of the first curve, with every curve's measured value.
  std::vector<const EnsembleFeatureResult*> shown;
  for (const EnsembleFeatureResult& f : e.features) {
    if (f.curve == e.features.front().curve) shown.push_back(&f);
  }
  ScratchFolder scratch;
  const std::string png_tmp = create_temporary_file(png_path);
  const std::size_t columns = std::min<std::size_t>(3, shown.size()), rows = (shown.size() + columns - 1) / columns;
  std::ostringstream gp;
  gp << preamble(png_tmp, static_cast<int>(380 * columns), static_cast<int>(320 * rows + 60))
     << "set multiplot layout " << rows << "," << columns << " title "
     << gp_string("Ensemble of " + std::to_string(e.members.size()) + " members at the fitted parameters: each member (grey), "
                  "their quartiles (box), mean +- total sd (blue), measured (red)")
     << incomplete_line(result) << " noenhanced font ',12'\n"
     << "set xrange [0.3:3.7]\nset xtics ('members' 1, 'mean' 2, 'measured' 3)\nset key off\nset style fill empty\n"
     << "set style boxplot nooutliers\nset boxwidth 0.4\n";
  for (std::size_t i = 0; i < shown.size(); ++i) {
    const EnsembleFeatureResult& f = *shown[i];
    std::string members, measured;
    for (std::size_t m = 0; m < f.members.size(); ++m) {
      const double jitter = 0.6 * ((static_cast<double>(m) + 0.5) / static_cast<double>(f.members.size()) - 0.5);
      members += data(1.0 + jitter) + ' ' + data(f.members[m]) + '\n';
    }
    for (const EnsembleFeatureResult& g : e.features) {
      if (g.name == f.name) measured += "3 " + data(g.measured) + '\n';
    }
    const std::string members_path = scratch.file("members" + std::to_string(i) + ".dat");
    const std::string measured_path = scratch.file("measured" + std::to_string(i) + ".dat");
    write_text(members_path, members);
    write_text(measured_path, measured);
    gp << "set title " << gp_string(f.name) << " noenhanced\n"
       << "plot " << gp_string(members_path) << " using (1):2 with boxplot lc rgb '#555555', \\\n"
       << "     '' using 1:2 with points pt 7 ps 0.8 lc rgb '#999999', \\\n"
       << "     '-' using 1:2:3 with yerrorbars pt 5 ps 1.2 lw 2 lc rgb '#1f77b4', \\\n"
       << "     " << gp_string(measured_path) << " using 1:2 with points pt 9 ps 1.8 lc rgb '#d62728'\n"
       << "2 " << data(f.mean) << ' ' << data(f.total_sd) << "\ne\n";
  }
  gp << "unset multiplot\n";
  run_gnuplot(scratch, gp.str(), png_tmp);
  return png_tmp;
}

void write_fit_plot(const std::string& png_path, const FitResult& result) {
  commit_temporary(stage_fit_plot(png_path, result), png_path);
}

void write_convergence_plot(const std::string& png_path, const FitResult& result) {
  commit_temporary(stage_convergence_plot(png_path, result), png_path);
}

void write_quicklook_plot(const std::string& png_path, const QuickLook& plot) {
  static const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e"};
  ScratchFolder scratch;
  const std::string png_tmp = create_temporary_file(png_path);
  std::ostringstream gp;
  gp << preamble(png_tmp, 1000, 650) << "set title " << gp_string(plot.title) << " noenhanced\n"
     << "set xlabel 'height ('.micro.'m)'\nset ylabel " << gp_string(plot.y_label) << " noenhanced\n"
     << "set key outside right top noenhanced\n";
  std::vector<std::string> series;
  for (std::size_t s = 0; s < plot.segment_names.size(); ++s) {
    std::string rows;
    for (std::size_t i = 0; i < plot.y.size() && i < plot.height_m.size(); ++i)
      if (plot.segment[i] == static_cast<int>(s)) rows += data(plot.height_m[i] * 1e6) + ' ' + data(plot.y[i] * plot.y_factor) + '\n';
    if (rows.empty()) continue;
    const std::string file = scratch.file("segment" + std::to_string(s) + ".dat");
    write_text(file, rows);
    series.push_back(gp_string(file) + " using 1:2 with points pt 7 ps 0.3 lc rgb '" + kColours[s % 5] +
                     "' title " + gp_string(std::to_string(s) + " " + plot.segment_names[s]));
  }
  if (plot.baseline_offset && plot.baseline_slope) {
    const auto at = [&](double h) { return data((*plot.baseline_offset + *plot.baseline_slope * h) * plot.y_factor); };
    const std::string file = scratch.file("baseline.dat");
    write_text(file, data(plot.baseline_from_m * 1e6) + ' ' + at(plot.baseline_from_m) + '\n' +
                         data(plot.baseline_to_m * 1e6) + ' ' + at(plot.baseline_to_m) + '\n');
    series.push_back(gp_string(file) + " using 1:2 with lines lw 3 lc rgb '#000000' title 'baseline (fitted range)'");
  }
  if (plot.contact) {
    const std::string file = scratch.file("contact.dat");
    write_text(file, data(plot.contact->first * 1e6) + ' ' + data(plot.contact->second * plot.y_factor) + '\n');
    series.push_back(gp_string(file) + " using 1:2 with points pt 6 ps 3 lw 2 lc rgb '#000000' title 'contact point'");
  }
  if (series.empty()) {
    gp << "set label 'no finite data points' at graph 0.5, graph 0.5 center\nplot [0:1][0:1] -1 notitle\n";
  } else {
    gp << "plot ";
    for (std::size_t k = 0; k < series.size(); ++k) gp << (k ? ", \\\n     " : "") << series[k];
    gp << "\n";
  }
  run_gnuplot(scratch, gp.str(), png_tmp);
  commit_temporary(png_tmp, png_path);
}

}  // namespace sootfit::fit
