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

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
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
if(VILC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
