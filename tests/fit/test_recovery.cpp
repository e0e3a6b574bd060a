// Synthetic recovery (sootfit recover): simulate at a truth, add noise, fit,
// over several seeds.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "../support/scratch.hpp"
#include "sootfit/fit/recovery.hpp"

using namespace sootfit;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::string kScene = std::string(SOOTFIT_SOURCE_DIR) + "/data/scenes/single_particle_pull.json";

// The single-particle pull-off scene shortened to ~1600 samples (about 10 ms
// per forward run), fitting the two Hamaker constants by Ceres: dir/fit.json
// and its placeholder curve. Returns dir.
fs::path write_config(const fs::path& dir, const json& extra_parameters) {
  json params = {{"hamaker.substrate.A_J", {{"initial", 2e-19}, {"lower", 1e-20}, {"upper", 2e-18}}},
                 {"hamaker.tip.A_J", {{"initial", 5e-19}, {"lower", 2e-19}, {"upper", 2e-17}}}};
  params.update(extra_parameters);
  // The curve file is replaced by the synthetic ones; it must exist to be read.
  std::ofstream(dir / "placeholder.csv") << "time_s,force_N\n0,0\n1,0\n2,0\n";
  const json config = {
      {"scene", kScene},
      {"scene_overrides", {{"protocol.final_height_m", 4.3e-8}, {"protocol.dwell_s", 1e-9}}},
      {"curves", json::array({{{"file", "placeholder.csv"}, {"axis", "time"}, {"noise_N", 1e-11}}})},
      {"residual", {{"kind", "pointwise"}}},
      {"parameters", params},
      {"optimizer", {{"threads", 2}, {"pipeline", json::array({{{"method", "ceres"}, {"relative_step", 0.01}}})}}},
  };
  std::ofstream(dir / "fit.json") << config.dump(2);
  return dir;
}

fit::RecoveryResult recover(const fs::path& dir, double noise, int seeds, const std::string& cache_folder = "") {
  const fit::FitConfig config = fit::read_fit_config((dir / "fit.json").string());
  fit::RecoveryOptions options;
  options.truth = {{"hamaker.substrate.A_J", 1e-19}, {"hamaker.tip.A_J", 1e-18}};
  options.noise_N = noise;
  options.seeds = seeds;
  options.work_dir = (dir / "curves").string();
  options.threads = 2;
  options.cache_folder = cache_folder;
  return fit::run_recovery(config, options);
}

long cache_entries(const fs::path& dir) {
  long n = 0;
  if (!fs::exists(dir)) return 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) n += entry.path().extension() == ".run";
  return n;
}

}  // namespace

// Noiseless data: the fit lands on the truth. Target (issue): relative error
// below 1 % for each parameter; Ceres on this smooth curve gets far closer.
TEST(Recovery, NoiselessDataRecoversTheTruth) {
  const test::ScratchDir scratch("recovery");
  const fit::RecoveryResult r = recover(write_config(scratch.path(), json::object()), 0.0, 1);
  ASSERT_EQ(r.parameters.size(), 2u);
  for (const fit::ParameterRecovery& p : r.parameters) {
    EXPECT_LT(p.relative_error, 0.01) << p.name << " fitted " << p.mean_fitted << " truth " << p.truth;
  }
}

// With noise of 1e-11 N (5 % of the 0.22 nN pull-off force) over 4 seeds:
// each fit within a few percent, and the 95 % intervals hold the truth in
// most seeds. With 4 seeds a coverage of 0.95 gives all four inside with
// probability 0.81 and at least three with 0.99, so at least 3 of 4 are required.
TEST(Recovery, NoisyDataIsCoveredByTheIntervals) {
  const test::ScratchDir scratch("recovery");
  const fs::path dir = write_config(scratch.path(), json::object());
  const fit::RecoveryResult r = recover(dir, 1e-11, 4);
  EXPECT_EQ(r.seeds, 4);
  for (const fit::ParameterRecovery& p : r.parameters) {
    EXPECT_LT(p.relative_error, 0.05) << p.name;
    EXPECT_GE(p.coverage, 0.75) << p.name;
    EXPECT_GT(p.mean_stderr, 0.0) << p.name;
  }
  fit::write_recovery_report(dir.string(), r);
  const json j = json::parse(std::ifstream(dir / "recovery.json"));
  for (const char* key : {"truth", "mean_fitted", "bias", "relative_error", "mean_stderr", "coverage"}) {
    EXPECT_TRUE(j["parameters"]["hamaker.tip.A_J"].contains(key)) << key;
  }
  EXPECT_EQ(j["evaluations_per_fit"].size(), 4u);
}

// A parameter the curve cannot tell: the rolling friction of the tip contact
// (the particle never rolls on the tip). The report says it is not
// recoverable instead of printing a fitted value.
TEST(Recovery, UnrecoverableParameterIsReportedAsSuch) {
  const test::ScratchDir scratch("recovery");
  const fs::path dir =
      write_config(scratch.path(), {{"tip.contact.rolling.mu", {{"initial", 0.3}, {"lower", 0.01}, {"upper", 1.0}}}});
  const fit::RecoveryResult r = recover(dir, 1e-11, 1);
  const auto it = std::find_if(r.parameters.begin(), r.parameters.end(),
                               [](const auto& p) { return p.name == "tip.contact.rolling.mu"; });
  ASSERT_NE(it, r.parameters.end());
  EXPECT_GT(it->not_identifiable, 0);
  const std::string md = fit::recovery_markdown(r);
  EXPECT_NE(md.find("not recoverable from these data"), std::string::npos) << md;
  const json j = fit::recovery_json(r);
  EXPECT_TRUE(j["parameters"]["tip.contact.rolling.mu"]["mean_fitted"].is_null());
  EXPECT_FALSE(j["parameters"]["tip.contact.rolling.mu"]["recoverable"].get<bool>());
}

// A seed whose fit runs out of budget is named, so that it can be run alone.
TEST(Recovery, ASeedOutOfBudgetIsNamed) {
  const test::ScratchDir scratch("recovery");
  const fs::path dir = write_config(scratch.path(), json::object());
  json config = json::parse(std::ifstream(dir / "fit.json"));
  config["optimizer"]["pipeline"] = json::array({{{"method", "LN_BOBYQA"}, {"max_evaluations", 3}}});
  std::ofstream(dir / "fit.json") << config.dump(2);
  const fit::RecoveryResult r = recover(dir, 1e-11, 2);
  EXPECT_FALSE(r.complete);
  for (const std::string seed : {"seed 1 of 2", "seed 2 of 2"}) {
    const bool named = std::any_of(r.warnings.begin(), r.warnings.end(), [&](const std::string& w) {
      return w.rfind(seed + ": the fit ran out of budget", 0) == 0;
    });
    EXPECT_TRUE(named) << seed;
  }
}

// With an evaluation cache, each seed's fit keeps its own (cache/seed<N>),
// so that its wall time stays the cost of one fit; run again, the recovery
// reads every run from those caches and gives the same fitted values bit for bit.
TEST(Recovery, EachSeedKeepsItsOwnCacheAndARerunReplaysIt) {
  const test::ScratchDir scratch("recovery_cache");
  const fs::path dir = write_config(scratch.path(), json::object());
  const std::string cache = (scratch.path() / "cache").string();
  const fit::RecoveryResult first = recover(dir, 1e-11, 2, cache);
  const long seed1 = cache_entries(scratch.path() / "cache" / "seed1"), seed2 = cache_entries(scratch.path() / "cache" / "seed2");
  EXPECT_GT(seed1, 0);
  EXPECT_GT(seed2, 0);
  EXPECT_EQ(cache_entries(scratch.path() / "cache"), seed1 + seed2);  // nothing outside the seeds' folders
  const fit::RecoveryResult again = recover(dir, 1e-11, 2, cache);
  EXPECT_EQ(cache_entries(scratch.path() / "cache"), seed1 + seed2);  // no run that was not there before
  ASSERT_EQ(first.parameters.size(), again.parameters.size());
  for (std::size_t p = 0; p < first.parameters.size(); ++p) EXPECT_EQ(first.parameters[p].fitted, again.parameters[p].fitted);
}
