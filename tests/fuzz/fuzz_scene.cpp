// libFuzzer harness: the scene reader (read_scene).
// The input is the scene file, written into data/scenes/ of a scratch copy of the
// repository layout (see fuzz_support.hpp), so the aggregate names of the shipped
// scenes resolve to small valid aggregates and the fuzzer explores the JSON.
//
// Built by tests/fuzz/CMakeLists.txt (tools/fuzz.sh), not by the main build.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    sootfit_fuzz::read_scene_input(data, size);
  } catch (const sootfit::InputError& e) {
    sootfit_fuzz::rejected(e);
  }
  return 0;  // anything else thrown escapes: libFuzzer reports it as a crash
}
