// libFuzzer harness: the measured-curve reader (read_measured_curve).
// The input is the CSV file; see read_measured_curve_input in fuzz_support.hpp.
//
// Built by tests/fuzz/CMakeLists.txt (tools/fuzz.sh), not by the main build.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    sootfit_fuzz::read_measured_curve_input(data, size);
  } catch (const sootfit::InputError& e) {
    sootfit_fuzz::rejected(e);
  }
  return 0;  // anything else thrown escapes: libFuzzer reports it as a crash
}
