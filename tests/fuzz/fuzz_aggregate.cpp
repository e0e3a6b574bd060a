// libFuzzer harness: the aggregate readers (read_aggregate), all three formats.
// The first byte chooses the format ('m' Mackowski, 'v' VTK, 'x' XYZ), the rest is
// the file; see read_aggregate_input in fuzz_support.hpp. The seeds in
// tests/fuzz/corpus/fuzz_aggregate/ start with the letter.
//
// Built by tests/fuzz/CMakeLists.txt (tools/fuzz.sh), not by the main build.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    sootfit_fuzz::read_aggregate_input(data, size);
  } catch (const sootfit::InputError& e) {
    sootfit_fuzz::rejected(e);
  }
  return 0;  // anything else thrown escapes: libFuzzer reports it as a crash
}
