#pragma once
// Shared pieces of the libFuzzer harnesses (tests/fuzz/fuzz_*.cpp).
//
// The readers take paths, so every harness writes the fuzz input to a file and
// reads it back. The scene and fit-configuration harnesses read files that name
// other files (aggregates, scenes, curves): a scratch tree is laid out at
// start-up that mirrors the repository layout around its shipped files,
//
//   <tmp>/main/data/scenes/*.json      (copies of the shipped scenes)
//   <tmp>/main/data/aggregates/*       (copies of the shipped aggregates)
//   <tmp>/main/data/curves/*.csv       (a small valid curve per shipped name)
//   <tmp>/main/fits/fuzz/              (where the fit configuration is written)
//   <tmp>/shared/data/aggregates/...   (small hand-made stand-ins for the names
//   <tmp>/shared/data/afm/...           the shipped scenes and fits refer to)
//
// and the harness writes its input there, so the names in the seed corpus
// resolve to small valid files and the fuzzer spends its time on the JSON
// structure. Nothing is read from shared/: the stand-ins are written here.
//
// Only sootfit::InputError is caught by the harnesses; anything else escaping a
// reader (std::bad_alloc, std::out_of_range, filesystem_error, nlohmann
// exceptions, a crash, a sanitizer report) is a finding.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "sootfit/core/errors.hpp"
#include "sootfit/fit/fit_config.hpp"
#include "sootfit/io/aggregate_io.hpp"
#include "sootfit/io/measured_curve.hpp"
#include "sootfit/io/scene_reader.hpp"

#ifndef SOOTFIT_SOURCE_DIR
#error "SOOTFIT_SOURCE_DIR must name the repository root (tests/fuzz/CMakeLists.txt defines it)"
#endif

namespace sootfit_fuzz {

namespace fs = std::filesystem;

inline void write_file(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  if (!out) {
    std::fprintf(stderr, "fuzz harness: cannot write %s\n", path.c_str());
    std::abort();
  }
}

inline void write_input(const fs::path& path, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) {
    std::fprintf(stderr, "fuzz harness: cannot write %s\n", path.c_str());
    std::abort();
  }
}

// A small Mackowski aggregate (units of R): a bent chain of touching spheres.
inline std::string small_mackowski(int n) {
  std::string text;
  for (int i = 0; i < n; ++i) {
    const double x = 1.995 * (i / 2 + (i % 2) * 0.5);
    const double y = (i % 2) * 1.995 * 0.8660254037844386;
    text += "1.  " + std::to_string(x) + " " + std::to_string(y) + " 1.0\n";
  }
  return text;
}

inline std::string small_vtk(int n) {
  std::string text = "# vtk DataFile Version 3.0\nsootfit fuzz stand-in\nASCII\nDATASET POLYDATA\n";
  text += "POINTS " + std::to_string(n) + " double\n";
  for (int i = 0; i < n; ++i) text += std::to_string(1.995 * i) + " 0 1\n";
  text += "VERTICES " + std::to_string(n) + " " + std::to_string(2 * n) + "\n";
  for (int i = 0; i < n; ++i) text += "1 " + std::to_string(i) + "\n";
  return text;
}

inline std::string small_curve() {
  std::string text = "time_s,displacement_m,force_N\n";
  for (int i = 0; i < 8; ++i) {
    const double z = i < 4 ? -1e-9 * i : -1e-9 * (7 - i) + 0.5e-9;
    text += std::to_string(i) + "e-9," + std::to_string(z) + "," + std::to_string(1e-11 * (i % 3)) + "\n";
  }
  return text;
}

struct Workspace {
  fs::path root;   // <tmp>
  fs::path main;   // <tmp>/main: the repository stand-in
};

// The scratch tree's root, for the exit handler: a plain array, so that it is
// still there when the handler runs after the static objects are destroyed.
inline char g_workspace_root[4096] = {};

inline void remove_workspace() {
  std::error_code ec;
  if (g_workspace_root[0] == '/') fs::remove_all(g_workspace_root, ec);
}

// Lays out the scratch tree once per process and returns it.
inline const Workspace& workspace() {
  static const Workspace ws = [] {
    std::string pattern = (fs::temp_directory_path() / "sootfit-fuzz-XXXXXX").string();
    if (!mkdtemp(pattern.data())) {
      std::perror("fuzz harness: mkdtemp");
      std::abort();
    }
    std::snprintf(g_workspace_root, sizeof g_workspace_root, "%s", pattern.c_str());
    std::atexit(remove_workspace);
    Workspace w{pattern, fs::path(pattern) / "main"};
    const fs::path source(SOOTFIT_SOURCE_DIR);
    // The shipped scenes and aggregates, as they are.
    for (const char* dir : {"data/scenes", "data/aggregates"}) {
      fs::create_directories(w.main / dir);
      for (const auto& entry : fs::directory_iterator(source / dir))
        if (entry.is_regular_file() && entry.path().extension() != ".md")
          fs::copy_file(entry.path(), w.main / dir / entry.path().filename(),
                        fs::copy_options::overwrite_existing);
    }
    // The shipped curve is 230 kB: a small valid one under its name.
    for (const auto& entry : fs::directory_iterator(source / "data/curves"))
      if (entry.path().extension() == ".csv")
        write_file(w.main / "data/curves" / entry.path().filename(), small_curve());
    // Stand-ins for the files the shipped scenes and fits take from shared/.
    const fs::path shared = w.root / "shared/data";
    for (const char* n : {"50", "150", "300", "1000"})
      write_file(shared / "aggregates" / (std::string("mackowski_N") + n + ".txt"), small_mackowski(6));
    write_file(shared / "aggregates/aggregate5_deposited_N150.vtk", small_vtk(5));
    write_file(shared / "afm/aggregate5_experiment_force_displacement.csv", small_curve());
    fs::create_directories(w.main / "fits/fuzz");
    return w;
  }();
  return ws;
}

// The path of an input: `name` in `dir` of the repository stand-in, so that
// the relative names in it resolve the way they do for a shipped file at that
// place (the readers resolve them against the file's own folder). The working
// directory is left alone: libFuzzer's corpus and artifact paths stay as given.
inline std::string input_path(const char* dir, const char* name) {
  const fs::path where = workspace().main / dir;
  fs::create_directories(where);
  return (where / name).string();
}

// ---------------------------------------------------------------- the targets
// One function per harness: writes the input where it belongs and calls the
// reader, letting whatever it throws escape. The harnesses catch InputError
// only; tests/io/test_fuzz_regressions.cpp feeds the saved findings through the
// same functions.

// The measured-curve CSV, read with the default options and, when that works,
// once more without splitting at the turning point.
inline void read_measured_curve_input(const std::uint8_t* data, std::size_t size) {
  static const std::string path = input_path("data/curves", "fuzz_input.csv");
  write_input(path, data, size);
  (void)sootfit::io::read_measured_curve(path);
  sootfit::io::CurveReadOptions options;
  options.split_at_turning_point = false;
  (void)sootfit::io::read_measured_curve(path, options);
}

// An aggregate file. The first byte chooses the format: 'm' Mackowski, 'v' VTK,
// 'x' XYZ (any other byte: its value modulo 3, in that order); the rest is the
// file, read with a length unit of 14 nm.
inline void read_aggregate_input(const std::uint8_t* data, std::size_t size) {
  using sootfit::io::AggregateFormat;
  static const std::string path = input_path("data/aggregates", "fuzz_input");
  if (size == 0) return;
  const std::uint8_t selector = data[0];
  const AggregateFormat format = selector == 'm'   ? AggregateFormat::Mackowski
                                 : selector == 'v' ? AggregateFormat::Vtk
                                 : selector == 'x' ? AggregateFormat::Xyz
                                                   : static_cast<AggregateFormat>(selector % 3);
  write_input(path, data + 1, size - 1);
  (void)sootfit::io::read_aggregate(path, format, 1.4e-8);
}

// A scene file, as data/scenes/fuzz_input.json.
inline void read_scene_input(const std::uint8_t* data, std::size_t size) {
  static const std::string path = input_path("data/scenes", "fuzz_input.json");
  write_input(path, data, size);
  (void)sootfit::io::read_scene(path);
}

// A fit configuration, as fits/fuzz/fit.json.
inline void read_fit_config_input(const std::uint8_t* data, std::size_t size) {
  static const std::string path = input_path("fits/fuzz", "fit.json");
  write_input(path, data, size);
  (void)sootfit::fit::read_fit_config(path);
}

// The expected outcome of a bad input; with SOOTFIT_FUZZ_VERBOSE=1 in the
// environment its message is printed (to check what the seeds reach).
inline void rejected(const sootfit::InputError& e) {
  static const bool verbose = std::getenv("SOOTFIT_FUZZ_VERBOSE") != nullptr;
  if (verbose) std::fprintf(stderr, "InputError: %s\n", e.what());
}

}  // namespace sootfit_fuzz
