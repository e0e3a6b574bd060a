#pragma once
// The targets of the instrument-file harnesses (fuzz_jpk_force.cpp, ...):
// each reads the input with one reader, then calibrates every curve as the
// registry does (with and without overrides), analyses it (baseline, contact
// point, fittability) and converts it to the fitter's measured curve. Only
// sootfit::InputError is expected; anything else escaping is a finding.
// The text and Igor readers take the bytes directly; the zip readers take a
// file, written into the fuzz workspace.
#include <cstdint>
#include <string>
#include <vector>

#include "../../src/io/instrument/readers.hpp"
#include "fuzz_support.hpp"
#include "sootfit/io/instrument/instrument_curve.hpp"
#include "sootfit/io/instrument/preprocess.hpp"

namespace sootfit_fuzz {

inline void exercise_curves(const std::vector<sootfit::io::InstrumentCurve>& curves) {
  for (const auto& read : curves) {
    for (const bool overridden : {false, true}) {
      sootfit::io::InstrumentCurve c = read;
      sootfit::io::CalibrationOverrides o;
      if (overridden) o.spring_constant_N_m = 0.1, o.sensitivity_m_V = 5e-8;
      sootfit::io::instrument::calibrate(c, o);
      (void)sootfit::io::analyse_curve(c);
      for (const char* axis : {"", "measured", "separation", "time"}) {
        try {
          (void)sootfit::io::to_measured_curve(c, {axis, true, true});
        } catch (const sootfit::InputError& e) {
          rejected(e);
        }
      }
    }
  }
}

inline std::string text_of(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

inline void read_jpk_force_input(const std::uint8_t* data, std::size_t size) {
  static const std::string path = input_path("data/curves", "fuzz_input.jpk-force");
  write_input(path, data, size);
  exercise_curves(sootfit::io::instrument::read_jpk_force(path));
}

inline void read_jpk_force_map_input(const std::uint8_t* data, std::size_t size) {
  static const std::string path = input_path("data/curves", "fuzz_input.jpk-force-map");
  write_input(path, data, size);
  exercise_curves(sootfit::io::instrument::read_jpk_force_map(path));
}

inline void read_jpk_text_input(const std::uint8_t* data, std::size_t size) {
  exercise_curves(sootfit::io::instrument::read_jpk_text("fuzz_input.txt", text_of(data, size)));
}

inline void read_igor_ibw_input(const std::uint8_t* data, std::size_t size) {
  exercise_curves(sootfit::io::instrument::read_igor_ibw("fuzz_input.ibw", text_of(data, size)));
}

inline void read_ntmdt_text_input(const std::uint8_t* data, std::size_t size) {
  exercise_curves(sootfit::io::instrument::read_ntmdt_text("fuzz_input.txt", text_of(data, size)));
}

inline void read_afm_workshop_input(const std::uint8_t* data, std::size_t size) {
  exercise_curves(sootfit::io::instrument::read_afm_workshop("fuzz_input.csv", text_of(data, size)));
}

inline void read_nanoscope_text_input(const std::uint8_t* data, std::size_t size) {
  exercise_curves(sootfit::io::instrument::read_nanoscope_text("fuzz_input.txt", text_of(data, size)));
}

}  // namespace sootfit_fuzz
