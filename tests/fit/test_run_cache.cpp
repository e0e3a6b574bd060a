// The evaluation cache and the forward-run requests (suite `RunCache`): an
// outcome survives encoding bit for bit; an entry reads back as written and a
// damaged or foreign one is never used; the key follows every input of a run
// (the document to the last bit, the aggregate file's bytes) and nothing
// else; and a fit's objective reading its runs from the cache gives bitwise
// the evaluations it computed, without running anything.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include <Eigen/Core>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../support/quick_fit.hpp"
#include "../support/scratch.hpp"
#include "sootfit/fit/fit_config.hpp"
#include "sootfit/fit/forward_model.hpp"
#include "sootfit/fit/forward_run.hpp"
#include "sootfit/fit/objective.hpp"
#include "sootfit/fit/run_cache.hpp"

namespace {

namespace fs = std::filesystem;
using namespace sootfit;
using sootfit::test::ScratchDir;

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

fit::RunOutcome sample_outcome() {
  fit::RunOutcome o;
  for (double v : {0.0, -0.0, 1e-310, 3.0e-9, -1.2345678901234567e-10}) {
    afm::CurveSample s{};
    s.time_s = v;
    s.tip_z_m = -v;
    s.base_z_m = v * 2;
    s.force_tip_N = std::nextafter(v, 1.0);
    s.force_apparent_N = v / 3;
    s.relax_steps = 12345;
    s.relaxed = v > 0;
    s.event = -2;
    o.result.curve.push_back(s);
  }
  o.result.breaks.push_back({1e-9, 3, 7, 2.5e-19, 1e-19});
  o.result.steps_done = 99;
  o.result.wall_seconds = 0.25;
  o.result.quasi_static = true;
  o.result.unrelaxed_steps = 2;
  return o;
}

void expect_same(const fit::RunOutcome& a, const fit::RunOutcome& b) {
  ASSERT_EQ(a.result.curve.size(), b.result.curve.size());
  for (std::size_t i = 0; i < a.result.curve.size(); ++i) {
    const afm::CurveSample &x = a.result.curve[i], &y = b.result.curve[i];
    EXPECT_TRUE(same_bits(x.time_s, y.time_s) && same_bits(x.tip_z_m, y.tip_z_m) && same_bits(x.base_z_m, y.base_z_m) &&
                same_bits(x.force_tip_N, y.force_tip_N) && same_bits(x.force_apparent_N, y.force_apparent_N))
        << "sample " << i;
    EXPECT_EQ(x.relax_steps, y.relax_steps);
    EXPECT_EQ(x.relaxed, y.relaxed);
    EXPECT_EQ(x.event, y.event);
  }
  ASSERT_EQ(a.result.breaks.size(), b.result.breaks.size());
  EXPECT_EQ(a.result.breaks[0].j, b.result.breaks[0].j);
  EXPECT_EQ(a.result.steps_done, b.result.steps_done);
  EXPECT_EQ(a.result.unrelaxed_steps, b.result.unrelaxed_steps);
  EXPECT_EQ(a.result.quasi_static, b.result.quasi_static);
  EXPECT_EQ(a.status, b.status);
}

TEST(RunCache, AnOutcomeSurvivesEncodingBitForBit) {
  const fit::RunOutcome o = sample_outcome();
  expect_same(o, fit::decode_outcome(fit::encode(o)));
  fit::RunOutcome unstable;
  unstable.status = fit::RunStatus::Unstable;
  unstable.error_problem = "the run became unstable at step 7";
  const fit::RunOutcome back = fit::decode_outcome(fit::encode(unstable));
  EXPECT_EQ(back.status, fit::RunStatus::Unstable);
  EXPECT_EQ(back.error_problem, unstable.error_problem);
  // A cut message is refused, not read short.
  const std::string bytes = fit::encode(o);
  EXPECT_THROW(fit::decode_outcome(bytes.substr(0, bytes.size() - 3)), std::runtime_error);
}

TEST(RunCache, AnEntryReadsBackAsWrittenAndADamagedOneIsNeverUsed) {
  const ScratchDir dir("run_cache_entries");
  const fit::RunCache cache((dir / "cache").string());
  const std::string key(64, 'a'), other(64, 'b');
  EXPECT_FALSE(cache.find(key).has_value());
  cache.store(key, sample_outcome());
  const auto hit = cache.find(key);
  ASSERT_TRUE(hit.has_value());
  EXPECT_TRUE(hit->from_cache);
  expect_same(*hit, sample_outcome());

  const std::string path = cache.entry_path(key);
  std::string bytes = test::slurp(path);
  // One bit flipped in the payload: the checksum no longer matches.
  std::string flipped = bytes;
  flipped[flipped.size() - 9] ^= 0x01;
  test::write_text(path, flipped);
  EXPECT_FALSE(cache.find(key).has_value());
  // Cut short (as a crash in the middle of a write could leave it without the rename).
  test::write_text(path, bytes.substr(0, bytes.size() / 2));
  EXPECT_FALSE(cache.find(key).has_value());
  // Another key's entry under this key's name.
  cache.store(other, sample_outcome());
  test::write_text(path, test::slurp(cache.entry_path(other)));
  EXPECT_FALSE(cache.find(key).has_value());
  // Runs cut short by a stop request are not results: never stored.
  fit::RunOutcome interrupted;
  interrupted.status = fit::RunStatus::Interrupted;
  const std::string third(64, 'c');
  cache.store(third, interrupted);
  EXPECT_FALSE(fs::exists(cache.entry_path(third)));
  // No temporary file is left behind.
  for (const auto& entry : fs::recursive_directory_iterator(dir / "cache")) EXPECT_NE(entry.path().extension(), ".tmp");
}

TEST(RunCache, TheKeyFollowsEveryInputOfARunAndNothingElse) {
  const ScratchDir dir("run_cache_key");
  test::write_text(dir / "agg.xyz", "1\nx y z\n0 0 0\n");
  fit::RunRequest r;
  r.scene_path = (dir / "scene.json").string();
  r.document = {{"aggregate", {{"file", "agg.xyz"}}}, {"necks", {{"e_crit_J", 1e-19}}}};
  r.label = "one label";
  const std::string key = fit::run_key(r);
  EXPECT_EQ(key.size(), 64u);

  fit::RunRequest relabelled = r;
  relabelled.label = "another label";
  relabelled.scene_text = "another text";
  EXPECT_EQ(fit::run_key(relabelled), key);  // what a run is called does not change what it computes

  fit::RunRequest last_bit = r;
  last_bit.document["necks"]["e_crit_J"] = std::nextafter(1e-19, 1.0);
  EXPECT_NE(fit::run_key(last_bit), key);

  test::write_text(dir / "agg.xyz", "1\nx y z\n0 0 1e-12\n");  // the aggregate file edited in place
  EXPECT_NE(fit::run_key(r), key);
}

// The quick fit's objective at three points, computed with a fresh cache,
// then read back by a second objective on the same folder.
TEST(RunCache, AFitReadingItsRunsFromTheCacheGetsBitwiseTheSameEvaluations) {
  const ScratchDir dir("run_cache_objective");
  const fit::FitConfig config = fit::read_fit_config(test::write_quick_fit(dir.path()).string());
  const fit::ForwardModel model(config, 1);
  std::vector<Eigen::VectorXd> points;
  for (double shift : {0.0, 0.1, -0.2}) points.push_back(config.parameters.initial_scaled().array() + shift);

  fit::Objective first(model, 2, nullptr, (dir / "cache").string());
  const std::vector<fit::Evaluation> computed = first.evaluate(points);
  EXPECT_EQ(first.run_counts().executed, 3);
  EXPECT_EQ(first.run_counts().cached, 0);

  fit::Objective second(model, 2, nullptr, (dir / "cache").string());
  const std::vector<fit::Evaluation> replayed = second.evaluate(points);
  EXPECT_EQ(second.run_counts().executed, 0);
  EXPECT_EQ(second.run_counts().cached, 3);
  for (std::size_t p = 0; p < points.size(); ++p) {
    ASSERT_EQ(computed[p].residuals.size(), replayed[p].residuals.size());
    for (Eigen::Index i = 0; i < computed[p].residuals.size(); ++i)
      ASSERT_TRUE(same_bits(computed[p].residuals[i], replayed[p].residuals[i])) << "point " << p << ", residual " << i;
    EXPECT_TRUE(same_bits(computed[p].chi_square, replayed[p].chi_square));
  }
}

}  // namespace
