cmake_minimum_required(VERSION 3.25)
project(sootfit VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Every dependency is a Debian package; tools/setup.sh installs them all.
# A missing one stops configuration with the name of the package to install.
macro(sootfit_require name debian_package)
  find_package(${name} ${ARGN})
  if(NOT ${name}_FOUND)
    message(FATAL_ERROR
      "sootfit needs ${name}: install the Debian package '${debian_package}' "
      "(or run tools/setup.sh, which installs every dependency).")
  endif()
endmacro()

sootfit_require(Eigen3 libeigen3-dev 3.4 NO_MODULE)
sootfit_require(Ceres libceres-dev)
sootfit_require(NLopt libnlopt-cxx-dev)
sootfit_require(HDF5 libhdf5-dev COMPONENTS C)  # the C API only: no libhdf5_cpp, whose exit handler calls H5close again
sootfit_require(GTest libgtest-dev)
sootfit_require(nlohmann_json nlohmann-json3-dev)
sootfit_require(CLI11 libcli11-dev CONFIG)
# libzip through pkg-config: Debian's libzip CMake package names tools that libzip-dev does not install.
find_package(PkgConfig)
if(PkgConfig_FOUND)
  pkg_check_modules(LIBZIP IMPORTED_TARGET libzip)
endif()
if(NOT LIBZIP_FOUND)
  message(FATAL_ERROR
    "sootfit needs libzip (JPK archives): install the Debian packages 'libzip-dev' and 'pkg-config' "
    "(or run tools/setup.sh, which installs every dependency).")
endif()

# sqrt without errno handling, and no floating-point traps assumed (the
# flags that record exceptions are never read): the same results, and loops
# with a division or sqrt under a condition can be vectorised (the neck forces).
add_compile_options(-fno-math-errno -fno-trapping-math)

# The build machine's vector width (-march=native): off by default so that a
# build runs on any x86-64. -ffp-contract=off keeps multiplications and
# additions separate (no fused multiply-add), so that a native build gives
# bitwise the results of a portable one.
option(SOOTFIT_NATIVE "Build for this machine's instruction set (-march=native)" OFF)
if(SOOTFIT_NATIVE)
  add_compile_options(-march=native -ffp-contract=off)
endif()

# AddressSanitizer + UndefinedBehaviorSanitizer on every target (tools/sanitize.sh).
option(SOOTFIT_SANITIZE "Build with -fsanitize=address,undefined" OFF)
if(SOOTFIT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
set(SOOTFIT_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)

# The library: every layer under src/ except the command-line front end.
file(GLOB_RECURSE SOOTFIT_LIB_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_SOURCE_DIR}/src/core/*.cpp ${CMAKE_SOURCE_DIR}/src/dem/*.cpp
  ${CMAKE_SOURCE_DIR}/src/io/*.cpp ${CMAKE_SOURCE_DIR}/src/afm/*.cpp
  ${CMAKE_SOURCE_DIR}/src/fit/*.cpp)
add_library(sootfit_lib STATIC ${SOOTFIT_LIB_SOURCES})
target_include_directories(sootfit_lib PUBLIC ${CMAKE_SOURCE_DIR}/include)
target_compile_options(sootfit_lib PRIVATE ${SOOTFIT_WARNINGS})
target_link_libraries(sootfit_lib PUBLIC
  Eigen3::Eigen Ceres::ceres NLopt::nlopt HDF5::HDF5 nlohmann_json::nlohmann_json PkgConfig::LIBZIP)
set_target_properties(sootfit_lib PROPERTIES OUTPUT_NAME sootfit)

file(GLOB_RECURSE SOOTFIT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/cli/*.cpp)
add_executable(sootfit ${SOOTFIT_CLI_SOURCES})
target_compile_options(sootfit PRIVATE ${SOOTFIT_WARNINGS})
target_link_libraries(sootfit PRIVATE sootfit_lib CLI11::CLI11)
target_compile_definitions(sootfit PRIVATE SOOTFIT_VERSION="${PROJECT_VERSION}")

# Forward runs farmed out over MPI ranks (mpirun -n K sootfit fit ...): on
# when Open MPI (libopenmpi-dev) is found; without it the program is the same
# but for that.
find_package(MPI COMPONENTS CXX QUIET)
option(SOOTFIT_MPI "Farm forward runs out over MPI ranks (needs libopenmpi-dev)" ${MPI_CXX_FOUND})
if(SOOTFIT_MPI)
  if(NOT MPI_CXX_FOUND)
    message(FATAL_ERROR "SOOTFIT_MPI needs MPI: install the Debian package 'libopenmpi-dev' (or run tools/setup.sh)")
  endif()
  target_sources(sootfit PRIVATE ${CMAKE_SOURCE_DIR}/src/mpi/mpi_runs.cpp)
  target_link_libraries(sootfit PRIVATE MPI::MPI_CXX)
  target_compile_definitions(sootfit PRIVATE SOOTFIT_MPI)
endif()

# Tests: one GoogleTest binary, every test registered with CTest.
enable_testing()
include(GoogleTest)
file(GLOB_RECURSE SOOTFIT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*.cpp)
# tests/fuzz holds the libFuzzer harnesses, a project of its own (tools/fuzz.sh).
list(FILTER SOOTFIT_TEST_SOURCES EXCLUDE REGEX "/tests/fuzz/")
add_executable(sootfit_tests ${SOOTFIT_TEST_SOURCES})
target_link_libraries(sootfit_tests PRIVATE sootfit_lib GTest::gtest GTest::gtest_main)
target_compile_definitions(sootfit_tests PRIVATE
  SOOTFIT_SHARED_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data"
  SOOTFIT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  SOOTFIT_EXE="$<TARGET_FILE:sootfit>"
  SOOTFIT_MPI_BUILT=$<BOOL:${SOOTFIT_MPI}>)
add_dependencies(sootfit_tests sootfit)
gtest_discover_tests(sootfit_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# MPI: the demo fit under mpirun (tests/mpi/test_mpi.sh).
if(SOOTFIT_MPI)
  foreach(case same-report dead-rank)
    add_test(NAME Mpi.${case}
             COMMAND bash ${CMAKE_SOURCE_DIR}/tests/mpi/test_mpi.sh ${case} $<TARGET_FILE:sootfit>
                     ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/mpi_test_${case})
    set_tests_properties(Mpi.${case} PROPERTIES TIMEOUT 600)
  endforeach()
endif()
