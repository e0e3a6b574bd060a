# libFuzzer harnesses for the readers of outside input (src/io/, the fit
# configuration). A separate small project, built with clang by tools/fuzz.sh:
#
#   cmake -S tests/fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++
#
# The library sources the readers need are compiled again here, with the
# coverage instrumentation and the sanitizers.
cmake_minimum_required(VERSION 3.25)
project(sootfit_fuzz LANGUAGES C CXX)

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzz harnesses need clang (libFuzzer): configure with "
                      "-DCMAKE_CXX_COMPILER=clang++ (Debian packages clang-14, libclang-rt-14-dev and llvm-14; tools/setup.sh installs them)")
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
# -O1 -g: fast enough to fuzz, and line numbers in the sanitizer reports.
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O1 -g")

get_filename_component(SOOTFIT_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)

set(SOOTFIT_FUZZ_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined
                            -fno-omit-frame-pointer)
add_compile_options(-fno-math-errno)

# The readers and what they call: the link closure of the four harnesses (the
# rest of the library is not compiled here, to keep the build short). A reader
# that comes to call code in another file gives an undefined reference when
# the harnesses link: add that file here.
set(SOOTFIT_FUZZ_LIB_SOURCES
  src/core/atomic_file.cpp src/core/message_text.cpp src/core/number_text.cpp src/core/resource_limits.cpp
  src/io/aggregate_io.cpp src/io/json_object.cpp src/io/json_text.cpp src/io/measured_curve.cpp
  src/io/scene_blocks.cpp src/io/scene_checks.cpp src/io/scene_reader.cpp
  src/dem/air_drag.cpp src/dem/hamaker.cpp src/dem/neck_graph.cpp src/dem/pair_list.cpp src/dem/time_step.cpp
  src/dem/necks.cpp src/dem/bonded_contact_necks.cpp src/dem/connector_spring_necks.cpp
  src/afm/protocol.cpp src/afm/tip.cpp
  src/fit/ensemble_config.cpp src/fit/features.cpp src/fit/fit_config.cpp src/fit/parameter_hints.cpp)
file(GLOB SOOTFIT_FUZZ_INSTRUMENT_SOURCES RELATIVE ${SOOTFIT_ROOT} CONFIGURE_DEPENDS ${SOOTFIT_ROOT}/src/io/instrument/*.cpp)
list(APPEND SOOTFIT_FUZZ_LIB_SOURCES ${SOOTFIT_FUZZ_INSTRUMENT_SOURCES})
list(TRANSFORM SOOTFIT_FUZZ_LIB_SOURCES PREPEND ${SOOTFIT_ROOT}/)

add_library(sootfit_fuzz_lib STATIC ${SOOTFIT_FUZZ_LIB_SOURCES})
target_include_directories(sootfit_fuzz_lib PUBLIC ${SOOTFIT_ROOT}/include)
target_compile_options(sootfit_fuzz_lib PUBLIC ${SOOTFIT_FUZZ_SANITIZERS} PRIVATE -fsanitize=fuzzer-no-link)
target_link_libraries(sootfit_fuzz_lib PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PkgConfig::LIBZIP)
# The heavy headers once, not in every file: a third off the build time.
target_precompile_headers(sootfit_fuzz_lib PRIVATE <nlohmann/json.hpp> <Eigen/Core> <Eigen/Geometry>
                          <filesystem> <map> <sstream> <string> <vector>)

foreach(harness fuzz_measured_curve fuzz_aggregate fuzz_scene fuzz_fit_config
                fuzz_jpk_force fuzz_jpk_force_map fuzz_jpk_text fuzz_igor_ibw fuzz_ntmdt_text fuzz_afm_workshop fuzz_nanoscope_text)
  add_executable(${harness} ${harness}.cpp)
  target_compile_definitions(${harness} PRIVATE SOOTFIT_SOURCE_DIR="${SOOTFIT_ROOT}")
  target_compile_options(${harness} PRIVATE -fsanitize=fuzzer)
  target_link_options(${harness} PRIVATE -fsanitize=fuzzer ${SOOTFIT_FUZZ_SANITIZERS})
  target_link_libraries(${harness} PRIVATE sootfit_fuzz_lib)
endforeach()

# The readers' own tests under the same sanitizers, against the same sources
# (tools/sanitize.sh --readers, the quick sanitizer run CI does: a full
# -DSOOTFIT_SANITIZE=ON build of the project takes too long for CI).
option(SOOTFIT_FUZZ_READER_TESTS "Also build the reader tests (tests/io) under ASan/UBSan" ON)
if(SOOTFIT_FUZZ_READER_TESTS)
  find_package(GTest REQUIRED)
  add_executable(sootfit_reader_tests
    ${SOOTFIT_ROOT}/tests/io/test_aggregate_io.cpp ${SOOTFIT_ROOT}/tests/io/test_measured_curve.cpp
    ${SOOTFIT_ROOT}/tests/io/test_scene_reader.cpp ${SOOTFIT_ROOT}/tests/io/test_fuzz_regressions.cpp
    ${SOOTFIT_ROOT}/tests/io/test_strict_input.cpp
    ${SOOTFIT_ROOT}/tests/io/instrument/test_instrument_readers.cpp
    ${SOOTFIT_ROOT}/tests/io/instrument/test_instrument_bad_input.cpp
    ${SOOTFIT_ROOT}/tests/io/instrument/test_instrument_text_exports.cpp
    ${SOOTFIT_ROOT}/tests/io/instrument/test_instrument_preprocess.cpp
    ${SOOTFIT_ROOT}/tests/support/scratch.cpp)
  target_compile_definitions(sootfit_reader_tests PRIVATE
    SOOTFIT_SHARED_DATA_DIR="${SOOTFIT_ROOT}/../shared/data" SOOTFIT_SOURCE_DIR="${SOOTFIT_ROOT}")
  target_link_options(sootfit_reader_tests PRIVATE ${SOOTFIT_FUZZ_SANITIZERS})
  target_link_libraries(sootfit_reader_tests PRIVATE sootfit_fuzz_lib GTest::gtest GTest::gtest_main)
  enable_testing()
  include(GoogleTest)
  gtest_discover_tests(sootfit_reader_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endif()
