// Mutation fuzzing of the command line (suite `CliMutations`, issue 17): a
// few hundred mutated scenes, fit configurations and measured curves, each
// run through the real `sootfit` (simulate for a scene, fit for the other
// two). Every run must end by itself with exit code 0 (done), 2 (bad input),
// 3 (unstable simulation) or 4 (fit budget spent): never killed by a signal,
// never 1 (an unexpected failure), never hanging. The mutations come from a
// fixed seed, so every run of the test tries the same inputs; the base inputs
// are tiny (one particle, 200 steps; a fit of two evaluations), so that all
// of them take well under a minute (about 30 s on the loaded 2-core machine).
// SOOTFIT_MUTATION_SEED=N runs the inputs of another seed.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../support/scratch.hpp"
#include "../support/subprocess.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using sootfit::test::Child;
using sootfit::test::ScratchDir;
using sootfit::test::slurp;
using sootfit::test::write_text;

const std::string kSource = SOOTFIT_SOURCE_DIR;
constexpr std::uint64_t kSeed = 17;
constexpr int kScenes = 120, kConfigs = 90, kCurves = 90;

// The seed: kSeed, or SOOTFIT_MUTATION_SEED to explore other inputs by hand.
std::uint64_t seed() {
  const char* given = std::getenv("SOOTFIT_MUTATION_SEED");
  return given ? std::stoull(given) : kSeed;
}

// Pieces the mutations insert: syntax, extreme numbers, a NUL byte, deep
// nesting, a key given twice, a long string.
const std::vector<std::string> kTokens = {
    "{", "}", "[", "]", "\"", ",", ":", "1e309", "-1e309", "1e308", "-1e308", "1e-320", "0", "-0", "-1",
    "1e300", "NaN", "inf", "null", "true", "\"x\"", std::string(1, '\0'), std::string(300, '['),
    "\"seed\": 3, \"seed\": 4,", "18446744073709551616", "9223372036854775807", std::string(5000, 'a'),
    "x_furlong", "\n", ";", "\t", "#", "1,2,3,4,5", "e", "."};
const std::vector<std::string> kNumbers = {"1e308", "-1e308", "0", "-0", "1e-320", "1e300", "-1", "1e-300",
                                           "9223372036854775807", "1e15", "2", "1e-9", "3.5"};

// Values that replace one value of a JSON input.
const std::vector<json> kValues = {0, -1, 1, 1e308, -1e308, 1e-300, 1e15, 2.5, 9223372036854775807LL, "auto", "x",
                                   "", nullptr, true, json::array(), json::object(), json::array({1, 2, 3}),
                                   json::array({json::array({json::array()})}), std::string(3000, 'v')};

// Deterministic across platforms: only the engine's raw output is used.
class Mutator {
 public:
  explicit Mutator(std::uint64_t seed) : engine_(seed) {}

  std::size_t below(std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(engine_() % n); }

  // A JSON document: half the time a mutation of one value (so that the
  // input stays JSON and reaches the reader's checks and the run), else of
  // the text.
  std::string mutate_json(const std::string& text) {
    if (below(2) == 0) return mutate(text);
    json document = json::parse(text);
    std::vector<json::json_pointer> values;
    collect(document, json::json_pointer(), values);
    const json::json_pointer at = values[below(values.size())];
    json& value = document[at];
    switch (below(4)) {
      case 0:  // another value of any kind
        value = kValues[below(kValues.size())];
        break;
      case 1:  // a number scaled by a power of ten, from 1e-12 to 1e12
        if (value.is_number()) value = value.get<double>() * std::pow(10.0, static_cast<double>(below(25)) - 12.0);
        break;
      case 2:  // a key (or an array element) removed
        if (!at.empty()) {
          json& parent = document[at.parent_pointer()];
          if (parent.is_object()) parent.erase(at.back());
          else parent.erase(static_cast<std::size_t>(std::stoul(at.back())));
        }
        break;
      default:  // an unknown key added beside it
        if (!at.empty() && document[at.parent_pointer()].is_object()) document[at.parent_pointer()]["extra"] = 1;
        break;
    }
    return document.dump(2);
  }

  // One to three mutations of `text`: a byte changed, a span deleted or
  // repeated, a token inserted, or a number replaced by another.
  std::string mutate(std::string text) {
    const std::size_t count = 1 + below(3);
    for (std::size_t k = 0; k < count && !text.empty(); ++k) {
      const std::size_t at = below(text.size());
      switch (below(5)) {
        case 0: text[at] = static_cast<char>(engine_() & 0xff); break;
        case 1: text.erase(at, 1 + below(20)); break;
        case 2: text.insert(at, text.substr(at, 1 + below(40))); break;
        case 3: text.insert(at, kTokens[below(kTokens.size())]); break;
        default: replace_number(text, at); break;
      }
    }
    return text;
  }

 private:
  void replace_number(std::string& text, std::size_t from) {
    const std::size_t start = text.find_first_of("0123456789", from);
    if (start == std::string::npos) return;
    std::size_t end = start;
    while (end < text.size() && std::string("0123456789.eE+-").find(text[end]) != std::string::npos) ++end;
    text.replace(start, end - start, kNumbers[below(kNumbers.size())]);
  }

  static void collect(const json& node, const json::json_pointer& at, std::vector<json::json_pointer>& out) {
    out.push_back(at);
    if (node.is_object()) {
      for (const auto& [key, value] : node.items()) collect(value, at / key, out);
    } else if (node.is_array()) {
      for (std::size_t i = 0; i < node.size(); ++i) collect(node[i], at / i, out);
    }
  }

  std::mt19937_64 engine_;
};

class CliMutations : public ::testing::Test {
 protected:
  CliMutations() : dir_("cli_mutations") {
    fs::copy_file(kSource + "/data/aggregates/single_particle.xyz", dir_ / "single_particle.xyz");
    // The one-particle pull-off, 200 steps (3.2e-11 s), a curve row every 10.
    json scene = json::parse(slurp(kSource + "/data/scenes/single_particle_pull.json"));
    scene["aggregate"]["file"] = "single_particle.xyz";
    scene["time"] = {{"steps", 200}};
    scene["output"] = {{"sample_every_steps", 10}};
    scene_ = scene.dump(2);
    write_text(dir_ / "scene.json", scene_);
    // Twenty points of a measured curve within the run.
    std::ostringstream curve;
    curve << "# a made-up curve\ntime_s,force_N\n";
    for (int i = 0; i < 20; ++i) curve << 1.5e-12 * i << "," << -1e-12 * i << "\n";
    curve_ = curve.str();
    write_text(dir_ / "curve.csv", curve_);
    config_ = config_for("curve.csv");
    write_text(dir_ / "fit.json", config_);
  }

  static std::string config_for(const std::string& curve_file) {
    return json{{"scene", "scene.json"},
                {"curves", json::array({{{"file", curve_file}, {"axis", "time"}, {"noise_N", 1e-12}}})},
                {"residual", {{"kind", "pointwise"}}},
                {"parameters", {{"hamaker.tip.A_J", {{"initial", 4e-19}, {"lower", 1e-19}, {"upper", 1e-17}}}}},
                {"optimizer",
                 {{"pipeline", json::array({{{"method", "LN_BOBYQA"}, {"max_evaluations", 2}}})},
                  {"covariance", false},
                  {"threads", 1}}}}
        .dump(2);
  }

  // Runs sootfit on one mutated input; a failure names the input file (kept
  // in the scratch folder while the test runs) and shows its start.
  void run_case(const std::string& kind, int index, const std::vector<std::string>& args, const fs::path& input) {
    const fs::path log = dir_ / ("log_" + kind + "_" + std::to_string(index));
    fs::create_directories(log);
    Child child(args, log / "stdout.txt", log / "stderr.txt");
    const auto ended = child.wait_for(std::chrono::seconds(30));
    ++runs_;
    const std::string err = slurp(log / "stderr.txt");
    const std::string shown = slurp(input).substr(0, 300);
    if (!ended) {
      ADD_FAILURE() << kind << " " << index << " still running after 30 s: " << input << "\n" << shown;
      return;
    }
    EXPECT_EQ(ended->signal, 0) << kind << " " << index << " killed by signal " << ended->signal << ": " << input
                                << "\n" << shown << "\nstderr: " << err.substr(0, 500);
    const int code = ended->exit_code;
    EXPECT_TRUE(code == 0 || code == 2 || code == 3 || code == 4)
        << kind << " " << index << " exit code " << code << ": " << input << "\n" << shown
        << "\nstderr: " << err.substr(0, 500);
    if (code >= 0 && code < 5) ++by_code_[code];
    if (code == 2) ++refused_;
    EXPECT_LT(err.size(), 20000u) << kind << " " << index << ": " << err.size() << " bytes on stderr";
  }

  ScratchDir dir_;
  std::string scene_, curve_, config_;
  int runs_ = 0, refused_ = 0;
  int by_code_[5] = {};
};

TEST_F(CliMutations, MutatedInputsEndWithAKnownExitCode) {
  Mutator m(seed());
  for (int k = 0; k < kScenes; ++k) {
    const fs::path input = dir_ / ("scene_" + std::to_string(k) + ".json");
    write_text(input, m.mutate_json(scene_));
    run_case("scene", k, {"simulate", input.string(), "-q", "-o", (dir_ / "out_simulate").string()}, input);
  }
  for (int k = 0; k < kConfigs; ++k) {
    const fs::path input = dir_ / ("fit_" + std::to_string(k) + ".json");
    write_text(input, m.mutate_json(config_));
    run_case("fit", k, {"fit", input.string(), "-q", "-o", (dir_ / "out_fit").string()}, input);
  }
  for (int k = 0; k < kCurves; ++k) {
    const fs::path input = dir_ / ("curve_" + std::to_string(k) + ".csv");
    write_text(input, m.mutate(curve_));
    const fs::path config = dir_ / ("fit_curve_" + std::to_string(k) + ".json");
    write_text(config, config_for(input.filename().string()));
    run_case("curve", k, {"fit", config.string(), "-q", "-o", (dir_ / "out_curve").string()}, input);
  }
  std::cout << "cli mutations: " << runs_ << " runs: " << by_code_[0] << " done, " << by_code_[2] << " refused, "
            << by_code_[3] << " unstable, " << by_code_[4] << " out of budget\n";
  EXPECT_EQ(runs_, kScenes + kConfigs + kCurves);
  // The mutations must reach past the parser often enough to be worth it, and
  // be refused often enough to test the refusals.
  EXPECT_GT(refused_, runs_ / 5);
  EXPECT_LT(refused_, runs_);
}

}  // namespace
