#pragma once
// Error types shared by every layer. The command line maps InputError to exit
// code 2 and every other failure to exit code 1.
#include <stdexcept>
#include <string>

namespace sootfit {

// Bad input from a file the user gave: names the file, where in it (key or
// line), and what was expected.
class InputError : public std::runtime_error {
 public:
  InputError(const std::string& file, const std::string& where, const std::string& problem)
      : std::runtime_error(compose(file, where, problem)), file_(file), where_(where), problem_(problem) {}

  const std::string& file() const { return file_; }
  const std::string& where() const { return where_; }
  const std::string& problem() const { return problem_; }

 private:
  static std::string compose(const std::string& file, const std::string& where,
                             const std::string& problem) {
    std::string msg = file.empty() ? std::string("input") : file;
    if (!where.empty()) msg += ": " + where;
    return msg + ": " + problem;
  }
  std::string file_;
  std::string where_;
  std::string problem_;
};

// A simulation that cannot go on: a time step above the stability limit, or
// an integration that became unstable (non-finite numbers, runaway speeds).
class InstabilityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace sootfit
