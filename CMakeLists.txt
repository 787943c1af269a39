cmake_minimum_required(VERSION 3.25)
project(vilc VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(VILC_BUILD_TESTS "Build the unit tests" ON)
option(VILC_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(VILC_WERROR "Treat compiler warnings as errors" OFF)
option(VILC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VILC_CCACHE "Compile through ccache when it is installed" ON)
option(VILC_FUZZ "Build the libFuzzer targets of fuzz/ (clang; docs/fuzzing.md)" OFF)

# ccache, with the paths below the source tree hashed relative to it, so that
# every clone and worktree shares the cache (the cache itself is ccache's
# default, ~/.cache/ccache, or $CCACHE_DIR). A launcher given on the command
# line is kept.
if(VILC_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  find_program(VILC_CCACHE_PROGRAM ccache)
  if(VILC_CCACHE_PROGRAM)
    set(CMAKE_CXX_COMPILER_LAUNCHER env CCACHE_BASEDIR=${CMAKE_SOURCE_DIR} ${VILC_CCACHE_PROGRAM})
  endif()
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
# The fuzz targets (fuzz/, docs/fuzzing.md): every library compiled with
# libFuzzer's coverage instrumentation, under ASan + UBSan.
if(VILC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "VILC_FUZZ needs clang (libFuzzer): configure with "
                        "-DCMAKE_CXX_COMPILER=clang++-14 (scripts/fuzz does)")
  endif()
  set(VILC_SANITIZE ON)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
include(VilcHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
# urdfdom ships no version file, so it is found without a version.
find_package(urdfdom REQUIRED)
find_package(Ceres 2.1 REQUIRED)
find_package(TBB REQUIRED)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc calib3d imgcodecs features2d)
# The CRC-32 of the map file (mapping/map_io.cc).
find_package(ZLIB REQUIRED)
# Offscreen OpenGL on the CPU (Mesa llvmpipe) for the simulator's renderer.
# libOSMesa exports the GL entry points itself; linking libGL (glvnd) as well
# would route gl* calls to a GLX dispatcher without a context.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)

if(VILC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  # KDL is only a test reference: nothing outside tests and benchmarks links it.
  find_package(orocos_kdl REQUIRED)
  include(GoogleTest)
endif()
if(VILC_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  find_package(orocos_kdl REQUIRED)
endif()

add_subdirectory(src/vilc)
if(VILC_FUZZ)
  add_subdirectory(fuzz)
endif()
if(VILC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
include(VilcInstall)

if(VILC_BUILD_TESTS)
  # Installs into a temporary prefix, builds a project against it with
  # find_package(vilc) and runs the installed program from elsewhere.
  set(consumer_flags "")
  if(VILC_SANITIZE)
    set(consumer_flags "-fsanitize=address,undefined")
  endif()
  add_test(NAME vilc_install_test
           COMMAND bash ${PROJECT_SOURCE_DIR}/cmake/install_test/install_test.sh
                   ${PROJECT_BINARY_DIR} ${CMAKE_CXX_COMPILER}
                   "${CMAKE_CXX_COMPILER_LAUNCHER}" "${consumer_flags}")
  set_tests_properties(vilc_install_test PROPERTIES LABELS slow TIMEOUT 1200)
endif()
