#pragma once
// A scene: everything one simulated AFM experiment (or plain DEM run) needs,
// as plain data. Read from a scene file by io::read_scene.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sootfit/afm/cantilever.hpp"
#include "sootfit/afm/protocol.hpp"
#include "sootfit/afm/quasi_static.hpp"
#include "sootfit/afm/tip.hpp"
#include "sootfit/dem/simulation_spec.hpp"

namespace sootfit::afm {

struct NeckSummary {
  int candidates = 0;            // touching pairs within d_crit
  int dropped_loop_closing = 0;  // left out to keep a spanning forest
  int in_forest = 0;             // necks of the spanning forest
  int kept = 0;                  // after the fraction or list selection
  bool from_list = false;        // necks.list chose them: no pair was dropped to keep a forest
  std::string rest_length;       // necks.rest_length: "as_created" or "touching"
  double max_initial_energy_J = 0.0;  // largest stored energy of a kept neck at the start
  int overstressed_at_start = 0;      // kept necks whose E_crit is at most their initial energy
};

enum class CantileverMode { None, Filter, Coupled };

struct CantileverSpec {
  CantileverMode mode = CantileverMode::None;
  CantileverParams params{1.0, 1.0};
  double k_c_N_m = 0.0;        // coupled mode
  int filter_every_steps = 1;  // filter mode: input sampled every this many steps
};

struct OutputSpec {
  std::uint64_t sample_every_steps = 100;
  std::uint64_t trajectory_every_steps = 0;  // 0: no trajectory file
};

struct Scene {
  std::string path;         // the scene file
  std::string description;
  std::uint64_t seed = 1;
  dem::SimulationSpec dem;
  NeckSummary neck_summary;
  std::optional<TipParams> tip;
  std::optional<Protocol> protocol;  // with a tip (held at the start height for the quasi-static protocol)
  std::optional<QuasiStaticPath> quasi_static;  // protocol.profile "quasi_static"
  int probe_particle = -1;           // the particle under the tip at the start
  double tip_offset_x_m = 0.0;       // tip axis relative to the probe centre, in x-y
  double tip_offset_y_m = 0.0;
  CantileverSpec cantilever;
  std::uint64_t steps = 0;           // run length
  OutputSpec output;
  std::vector<std::string> warnings;
};

}  // namespace sootfit::afm
