# libFuzzer targets, one per file reader (docs/fuzzing.md): configured with
# -DVILC_FUZZ=ON and clang (the `fuzz` preset, scripts/fuzz). The top-level
# CMakeLists.txt instruments every library for coverage and turns on the
# sanitizers (VILC_SANITIZE); the targets link libFuzzer's main.

add_custom_target(vilc_fuzzers)
# The map target computes the CRC-32 of format 2 (zlib's, as map_io.cc).
find_package(ZLIB REQUIRED)

# vilc_add_fuzzer(NAME name DEPS ...): fuzz/<name>_fuzzer.cc as <name>_fuzzer.
function(vilc_add_fuzzer)
  cmake_parse_arguments(ARG "" "NAME" "DEPS" ${ARGN})
  set(target ${ARG_NAME}_fuzzer)
  add_executable(${target} ${ARG_NAME}_fuzzer.cc)
  # One source: nothing to batch, and clang-tidy finds it in compile_commands.json.
  set_target_properties(${target} PROPERTIES UNITY_BUILD OFF)
  target_link_libraries(${target} PRIVATE ${ARG_DEPS})
  target_include_directories(${target} PRIVATE ${VILC_SOURCE_ROOT})
  target_compile_definitions(${target} PRIVATE VILC_SOURCE_DIR="${VILC_SOURCE_ROOT}")
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  vilc_set_warnings(${target})
  target_compile_options(${target} PRIVATE -Werror)
  add_dependencies(vilc_fuzzers ${target})
endfunction()

vilc_add_fuzzer(NAME camera DEPS vilc_camera)
vilc_add_fuzzer(NAME urdf DEPS vilc_robot)
vilc_add_fuzzer(NAME rig DEPS vilc_robot)
vilc_add_fuzzer(NAME tum DEPS vilc_geometry)
vilc_add_fuzzer(NAME joints DEPS vilc_robot)
vilc_add_fuzzer(NAME deviations DEPS vilc_session)
vilc_add_fuzzer(NAME session DEPS vilc_session)
vilc_add_fuzzer(NAME status DEPS vilc_session)
vilc_add_fuzzer(NAME experiment DEPS vilc_session)
vilc_add_fuzzer(NAME map DEPS vilc_mapping ZLIB::ZLIB)
vilc_add_fuzzer(NAME result DEPS vilc_report)
