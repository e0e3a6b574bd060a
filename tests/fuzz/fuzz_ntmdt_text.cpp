// libFuzzer harness: the instrument reader read_ntmdt_text (src/io/instrument/),
// with the calibration, preprocessing and conversion after it; see
// read_ntmdt_text_input in fuzz_instrument.hpp.
//
// Built by tests/fuzz/CMakeLists.txt (tools/fuzz.sh), not by the main build.
#include <cstddef>
#include <cstdint>

#include "fuzz_instrument.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    sootfit_fuzz::read_ntmdt_text_input(data, size);
  } catch (const sootfit::InputError& e) {
    sootfit_fuzz::rejected(e);
  }
  return 0;  // anything else thrown escapes: libFuzzer reports it as a crash
}
