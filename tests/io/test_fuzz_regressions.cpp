// Inputs the fuzzers (tests/fuzz/, tools/fuzz.sh) found to break a reader, kept
// in tests/fuzz/regressions/<harness>/, one test each: the reader must read the
// input or reject it with an InputError, nothing else (no other exception, no
// crash, no hang, no sanitizer report in build-sanitize/).
//
// They go through the same functions as the harnesses (tests/fuzz/
// fuzz_support.hpp), which write the input into a scratch copy of the
// repository layout, so that the names in a scene or fit configuration resolve
// as they did when the fuzzer found it. Each input runs in a child process with
// a time limit, so that a crash or a hang fails its own test only.
//
// A new finding: copy the input from build-fuzz/crashes/ into
// tests/fuzz/regressions/<harness>/ under a name that says what it exercises.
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
#include <string>
#include <typeinfo>
#include <vector>

#include <gtest/gtest.h>

#include "../fuzz/fuzz_support.hpp"
#include "sootfit/core/errors.hpp"

namespace {

namespace fs = std::filesystem;

using Reader = void (*)(const std::uint8_t*, std::size_t);

const fs::path kRegressions = fs::path(SOOTFIT_SOURCE_DIR) / "tests/fuzz/regressions";
constexpr unsigned kTimeLimitSeconds = 30;  // an input is read in milliseconds

Reader reader_for(const std::string& harness) {
  if (harness == "fuzz_measured_curve") return sootfit_fuzz::read_measured_curve_input;
  if (harness == "fuzz_aggregate") return sootfit_fuzz::read_aggregate_input;
  if (harness == "fuzz_scene") return sootfit_fuzz::read_scene_input;
  if (harness == "fuzz_fit_config") return sootfit_fuzz::read_fit_config_input;
  return nullptr;
}

std::vector<std::uint8_t> bytes_of(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// "" if `bytes` is read or rejected with an InputError, else what escaped.
std::string outcome(Reader reader, const std::vector<std::uint8_t>& bytes) {
  try {
    reader(bytes.data(), bytes.size());
  } catch (const sootfit::InputError&) {
  } catch (const std::exception& e) {
    return std::string("escaped ") + typeid(e).name() + ": " + e.what();
  } catch (...) {
    return "escaped a non-standard exception";
  }
  return "";
}

// outcome() in a child process: also "" or what went wrong, a crash or a hang included.
std::string isolated_outcome(Reader reader, const std::vector<std::uint8_t>& bytes) {
  (void)sootfit_fuzz::workspace();  // laid out once, by this process, and removed at its exit
  int fds[2];
  if (::pipe(fds) != 0) return std::string("pipe: ") + std::strerror(errno);
  const pid_t pid = ::fork();
  if (pid < 0) return std::string("fork: ") + std::strerror(errno);
  if (pid == 0) {
    ::close(fds[0]);
    ::alarm(kTimeLimitSeconds);
    const std::string message = outcome(reader, bytes);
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
  EXPECT_EQ(isolated_outcome(reader, bytes_of(finding.file)), "") << "input " << finding.file.string();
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

}  // namespace
