// `sootfit fit` given a configuration without a folder in its path writes
// its report into the current folder (the configuration's folder).
#include <filesystem>

#include <gtest/gtest.h>

#include "../support/quick_fit.hpp"
#include "../support/scratch.hpp"
#include "../support/subprocess.hpp"

namespace {

TEST(FitCli, ConfigInTheCurrentFolder) {
  const sootfit::test::ScratchDir dir("fit_cli");
  sootfit::test::write_quick_fit(dir.path());
  const sootfit::test::RunResult r =
      sootfit::test::run_sootfit({"fit", "fit.json", "-q"}, dir.path(), {.working_dir = dir.path()});
  // The quick fit stops at its budget (4) after writing the report.
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 4) << "exit code " << r.exit_code << ": " << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "report.json")) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "report.md")) << r.err;
}

}  // namespace
