// sootfit synth SCENE --set k=v --noise SIGMA --seed S -o curve.csv: a
// synthetic measured curve (apparent force plus Gaussian noise) in the CSV
// form the fitter reads.
#include <iomanip>
#include <iostream>

#include <nlohmann/json.hpp>

#include "checks.hpp"
#include "commands.hpp"
#include "sootfit/afm/experiment.hpp"
#include "sootfit/core/atomic_file.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/dem/random.hpp"
#include "sootfit/io/scene_reader.hpp"

namespace sootfit::cli {

namespace {

struct SynthOptions {
  std::string scene;
  std::vector<std::string> sets;
  double noise_N = 0.0;
  std::uint64_t seed = 1;
  std::string out = "curve.csv";
  bool blind = false;     // leave the truth (scene values, noise, seed) out of the curve's header
  std::string truth_out;  // write the truth to this JSON file
};

// The truth of a synthetic curve, for a blind test to be scored against.
void write_truth(const SynthOptions& o, const std::vector<io::SceneOverride>& overrides) {
  nlohmann::json set = nlohmann::json::object();
  for (const io::SceneOverride& s : overrides) set[s.key] = s.value;
  const nlohmann::json truth = {{"curve", o.out}, {"scene", o.scene}, {"set", set}, {"noise_N", o.noise_N}, {"seed", o.seed}};
  write_file_atomic(o.truth_out, truth.dump(2) + "\n");
}

int run_synth(const SynthOptions& o) {
  if (stop_polling_ends()) return 130;  // one run that does not poll: a signal now ends it
  if (!(o.noise_N >= 0.0)) throw InputError("command line", "--noise", "expected a noise level >= 0 N");
  std::vector<io::SceneOverride> overrides;
  std::string settings;
  for (const std::string& s : o.sets) {
    overrides.push_back(io::SceneOverride::parse(s));
    settings += " --set " + s;
  }
  const afm::Scene scene = io::read_scene(o.scene, overrides);
  if (!scene.tip) throw InputError(o.scene, "tip", "a synthetic force curve needs a scene with a tip and a protocol");
  afm::Experiment experiment(scene);
  const afm::ExperimentResult result = experiment.run();
  for (const std::string& w : result.warnings) std::cerr << "warning: " << o.scene << ": " << w << "\n";
  if (result.unrelaxed_steps > 0) {
    std::cerr << "warning: " << o.scene << ": " << result.unrelaxed_steps
              << " rows are not equilibria (their relaxation ran out of protocol.max_relax_steps)\n";
  }
  Random rng(o.seed);
  const double z0 = result.curve.front().base_z_m;
  write_file_atomic(o.out, [&](std::ostream& out) {
    if (o.blind) {
      out << "# sootfit synth --blind: the scene, its values, the noise and the seed are not in this file\n";
    } else {
      out << "# sootfit synth " << o.scene << settings << " --noise " << o.noise_N << " --seed " << o.seed << "\n";
    }
    out << "# displacement_m is the base (or prescribed tip) height relative to its start\n";
    // A quasi-static curve has no time axis: one row per equilibrium, and a
    // segment column, since its displacement turns at the lowest point.
    const bool timed = !result.quasi_static;
    std::size_t turn = 0;
    for (std::size_t i = 0; i < result.curve.size(); ++i) {
      if (result.curve[i].base_z_m < result.curve[turn].base_z_m) turn = i;
    }
    out << (timed ? "time_s," : "") << "displacement_m,force_N" << (timed ? "" : ",segment") << "\n"
        << std::setprecision(17);
    for (std::size_t i = 0; i < result.curve.size(); ++i) {
      const afm::CurveSample& s = result.curve[i];
      if (timed) out << s.time_s << ',';
      out << s.base_z_m - z0 << ',' << s.force_apparent_N + o.noise_N * rng.normal();
      if (!timed) out << (i <= turn ? ",approach" : ",retract");
      out << '\n';
    }
  });
  if (!o.truth_out.empty()) write_truth(o, overrides);
  std::cout << "synth: " << result.curve.size() << " samples, noise " << o.noise_N << " N, written to " << o.out << "\n";
  return 0;
}

}  // namespace

Command add_synth(CLI::App& app) {
  auto o = std::make_shared<SynthOptions>();
  CLI::App* sub = app.add_subcommand("synth", "Make a synthetic measured curve from a scene (with Gaussian noise)");
  sub->add_option("scene", o->scene, "Scene file")->required();
  sub->add_option("--set", o->sets, "Scene value to use: dotted.key=value (repeatable), e.g. the true parameters");
  sub->add_option("--noise", o->noise_N, "Standard deviation of the Gaussian noise added to the force, N");
  non_negative(sub->add_option("--seed", o->seed, "Seed of the noise"));
  sub->add_flag("--blind", o->blind, "Leave the truth (scene, --set values, noise, seed) out of the curve's header");
  sub->add_option("--truth-out", o->truth_out, "Write the truth (scene, --set values, noise_N, seed) to this JSON file");
  sub->add_option("-o,--out", o->out, "Output CSV (time_s,displacement_m,force_N; for a quasi-static scene displacement_m,force_N,segment)");
  return [sub, o]() { return sub->parsed() ? run_synth(*o) : -1; };
}

}  // namespace sootfit::cli
