// Inputs the fuzzers (tests/fuzz/, tools/fuzz.sh) found to break a reader, kept
// in tests/fuzz/regressions/<harness>/, one test each: the reader must read the
// input or reject it with an InputError, nothing else (no other exception, no
// crash, no hang, no sanitizer report under tools/sanitize.sh). An input whose
// name starts with `bad_` is not a valid file: it must be rejected.
//
// They go through the same functions as the harnesses (tests/fuzz/
// fuzz_support.hpp), which write the input into a scratch copy of the
// repository layout, so that the names in a scene or fit configuration resolve
// as they did when the fuzzer found it. Each input runs in a child process with
// a time limit, so that a crash or a hang fails its own test only.
//
// A new finding: copy the input from build-fuzz/crashes/ into
// tests/fuzz/regressions/<harness>/ under a name that says what it exercises
// (`bad_...` unless the input is a valid file that must read).
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <ostream>
#include <string>
#include <typeinfo>
#include <vector>

#include <gtest/gtest.h>

#include "../fuzz/fuzz_instrument.hpp"
#include "../fuzz/fuzz_support.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/io/scene_reader.hpp"

namespace {

namespace fs = std::filesystem;

using Reader = void (*)(const std::uint8_t*, std::size_t);

const fs::path kRegressions = fs::path(SOOTFIT_SOURCE_DIR) / "tests/fuzz/regressions";
constexpr unsigned kTimeLimitSeconds = 10;  // an input is read in milliseconds

Reader reader_for(const std::string& harness) {
  if (harness == "fuzz_measured_curve") return sootfit_fuzz::read_measured_curve_input;
  if (harness == "fuzz_aggregate") return sootfit_fuzz::read_aggregate_input;
  if (harness == "fuzz_scene") return sootfit_fuzz::read_scene_input;
  if (harness == "fuzz_fit_config") return sootfit_fuzz::read_fit_config_input;
  if (harness == "fuzz_jpk_force") return sootfit_fuzz::read_jpk_force_input;
  if (harness == "fuzz_jpk_force_map") return sootfit_fuzz::read_jpk_force_map_input;
  if (harness == "fuzz_jpk_text") return sootfit_fuzz::read_jpk_text_input;
  if (harness == "fuzz_igor_ibw") return sootfit_fuzz::read_igor_ibw_input;
  if (harness == "fuzz_ntmdt_text") return sootfit_fuzz::read_ntmdt_text_input;
  if (harness == "fuzz_afm_workshop") return sootfit_fuzz::read_afm_workshop_input;
  if (harness == "fuzz_nanoscope_text") return sootfit_fuzz::read_nanoscope_text_input;
  return nullptr;
}

std::vector<std::uint8_t> bytes_of(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// "" if `bytes` is read (unless `must_reject`) or rejected with an InputError,
// else what went wrong.
std::string outcome(Reader reader, const std::vector<std::uint8_t>& bytes, bool must_reject = false) {
  try {
    reader(bytes.data(), bytes.size());
    if (must_reject) return "read without an InputError, but it is not a valid file";
  } catch (const sootfit::InputError&) {
  } catch (const std::exception& e) {
    return std::string("escaped ") + typeid(e).name() + ": " + e.what();
  } catch (...) {
    return "escaped a non-standard exception";
  }
  return "";
}

// outcome() in a child process: also "" or what went wrong, a crash or a hang included.
std::string isolated_outcome(Reader reader, const std::vector<std::uint8_t>& bytes, bool must_reject) {
  (void)sootfit_fuzz::workspace();  // laid out once, by this process, and removed at its exit
  int fds[2];
  if (::pipe(fds) != 0) return std::string("pipe: ") + std::strerror(errno);
  const pid_t pid = ::fork();
  if (pid < 0) return std::string("fork: ") + std::strerror(errno);
  if (pid == 0) {
    ::close(fds[0]);
    ::alarm(kTimeLimitSeconds);
    const std::string message = outcome(reader, bytes, must_reject);
    if (!message.empty()) (void)!::write(fds[1], message.data(), message.size());
    ::_exit(message.empty() ? 0 : 3);
  }
  ::close(fds[1]);
  std::string message;
  char buffer[4096];
  for (ssize_t n; (n = ::read(fds[0], buffer, sizeof buffer)) > 0;) message.append(buffer, static_cast<std::size_t>(n));
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return "";
  if (WIFEXITED(status) && WEXITSTATUS(status) == 3) return message;
  if (WIFSIGNALED(status) && WTERMSIG(status) == SIGALRM)
    return "did not finish within " + std::to_string(kTimeLimitSeconds) + " s (a hang)";
  if (WIFSIGNALED(status)) return std::string("crashed: ") + ::strsignal(WTERMSIG(status));
  return "exited with status " + std::to_string(WEXITSTATUS(status)) + " (a sanitizer report?)";
}

struct Finding {
  std::string harness;
  fs::path file;
};

void PrintTo(const Finding& finding, std::ostream* out) {
  *out << finding.harness << "/" << finding.file.filename().string();
}

std::vector<Finding> findings() {
  std::vector<Finding> out;
  for (const char* harness : {"fuzz_measured_curve", "fuzz_aggregate", "fuzz_scene", "fuzz_fit_config"}) {
    const fs::path dir = kRegressions / harness;
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    for (const auto& entry : fs::directory_iterator(dir, ec))
      if (entry.is_regular_file()) out.push_back({harness, entry.path()});
  }
  std::sort(out.begin(), out.end(), [](const Finding& a, const Finding& b) { return a.file < b.file; });
  return out;
}

// "fuzz_scene_step_count_overflow" for fuzz_scene/step_count_overflow.json.
std::string test_name(const ::testing::TestParamInfo<Finding>& info) {
  std::string name = info.param.harness + "_" + info.param.file.stem().string();
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return name;
}

class FuzzRegression : public ::testing::TestWithParam<Finding> {};

TEST_P(FuzzRegression, ReadOrInputError) {
  const Finding& finding = GetParam();
  const Reader reader = reader_for(finding.harness);
  ASSERT_NE(reader, nullptr) << finding.harness;
  const bool must_reject = finding.file.filename().string().starts_with("bad_");
  EXPECT_EQ(isolated_outcome(reader, bytes_of(finding.file), must_reject), "")
      << "input " << finding.file.string();
}

INSTANTIATE_TEST_SUITE_P(Saved, FuzzRegression, ::testing::ValuesIn(findings()), test_name);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(FuzzRegression);

// The seeds of the fuzzers are valid or deliberately bad inputs: none may
// break a reader either (a quick check that the harness functions work here).
TEST(FuzzRegression, SeedCorporaReadOrInputError) {
  const fs::path corpus = fs::path(SOOTFIT_SOURCE_DIR) / "tests/fuzz/corpus";
  int count = 0;
  for (const char* harness : {"fuzz_measured_curve", "fuzz_aggregate", "fuzz_scene", "fuzz_fit_config"}) {
    for (const auto& entry : fs::directory_iterator(corpus / harness)) {
      SCOPED_TRACE(entry.path().string());
      EXPECT_EQ(outcome(reader_for(harness), bytes_of(entry.path())), "");
      ++count;
    }
  }
  EXPECT_GT(count, 40);
}

// Found by reading the code next to the scene harness: `--set key=value` takes
// the value as JSON when it parses and as a plain string otherwise, but a
// number beyond the range of a double is neither a parse error nor a value:
// nlohmann throws out_of_range (406) and it escaped SceneOverride::parse.
TEST(FuzzRegression, SceneOverrideWithANumberBeyondDoubleRange) {
  for (const char* assignment : {"seed=1e400", "particles.radius_m=-2e999", "time.steps=1e400000"}) {
    SCOPED_TRACE(assignment);
    try {
      (void)sootfit::io::SceneOverride::parse(assignment);
    } catch (const sootfit::InputError&) {
    } catch (const std::exception& e) {
      ADD_FAILURE() << "escaped " << typeid(e).name() << ": " << e.what();
    }
  }
}

}  // namespace
