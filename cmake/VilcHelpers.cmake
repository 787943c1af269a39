# Helpers to declare one library per pipeline stage and its tests (COLMAP-style).

include(GNUInstallDirs)

set(VILC_SOURCE_ROOT ${CMAKE_SOURCE_DIR})
# The export set of every library declared with vilc_add_library (cmake/VilcInstall.cmake).
set(VILC_EXPORT_SET vilcTargets)
set(VILC_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/vilc)

function(vilc_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow
                                           -Wnon-virtual-dtor -Wold-style-cast)
  if(VILC_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  # A unity source #includes the .cc files, so GCC takes a class of one of
  # them with a member of an anonymous-namespace type for a header's class
  # (-Wsubobject-linkage). Builds without unity keep the warning; clang
  # (the fuzz build) has no such warning.
  if(CMAKE_UNITY_BUILD AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${target} PRIVATE -Wno-subobject-linkage)
  endif()
endfunction()

if(VILC_SANITIZE)
  # UBSan without three of its checks, which make up most of its compile
  # time on Eigen code (it doubles that of an ASan-only build; without them
  # about 1.2x): `null` (ASan reports a null dereference itself, as a SEGV
  # at address 0 with its stack), `alignment` (x86-64 loads unaligned
  # scalars, and Eigen's aligned vector loads fault loudly) and
  # `pointer-overflow` (pointer arithmetic that wraps).
  set(vilc_sanitizers -fsanitize=address,undefined
                      -fno-sanitize=alignment,null,pointer-overflow)
  # GCC's -Wmaybe-uninitialized is unreliable under -fsanitize (the GCC
  # manual says so): at -O1 with ASan it flags libstdc++'s own std::regex
  # compiler (regex_automaton.h, std::function moved out of a _State). The
  # release build keeps the warning.
  add_compile_options(${vilc_sanitizers} -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
  add_link_options(${vilc_sanitizers})
  add_compile_definitions(VILC_SANITIZED=1)
  # Under ASan, Eigen stops trusting malloc's 16-byte alignment and pads its
  # blocks itself (handmade_aligned_malloc), while Debian's libceres, built
  # without ASan, frees with plain free(): where an Eigen instantiation of
  # ours and one of libceres meet (BDCSVD inside ceres::Covariance), that is
  # a bad free. glibc's and ASan's malloc both align to 16 bytes on x86-64,
  # which is all Eigen needs with SSE2.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

# Installs the public headers of the current source directory once, under
# include/vilc/<module>/ (the path they are included by): every .h except the
# test helpers (*_testing.h, *_test_util.h).
function(vilc_install_headers)
  get_property(done GLOBAL PROPERTY VILC_HEADER_DIRS)
  if(CMAKE_CURRENT_SOURCE_DIR IN_LIST done)
    return()
  endif()
  set_property(GLOBAL APPEND PROPERTY VILC_HEADER_DIRS ${CMAKE_CURRENT_SOURCE_DIR})
  file(RELATIVE_PATH module ${VILC_SOURCE_ROOT}/src ${CMAKE_CURRENT_SOURCE_DIR})
  file(GLOB headers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
  list(FILTER headers EXCLUDE REGEX "(_testing|_test_util)\\.h$")
  install(FILES ${headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/${module}
          COMPONENT devel)
endfunction()

# vilc_add_library(NAME name SRCS ... DEPS ... [PRIVATE_DEPS ...])
# In the tree the library is `name`, `vilc::name` and vilc::<name without vilc_>;
# installed, it is exported as vilc::<name without vilc_> (vilc::odometry), with
# its headers (vilc_install_headers).
function(vilc_add_library)
  cmake_parse_arguments(ARG "" "NAME" "SRCS;DEPS;PRIVATE_DEPS" ${ARGN})
  string(REGEX REPLACE "^vilc_" "" export_name ${ARG_NAME})
  add_library(${ARG_NAME} ${ARG_SRCS})
  add_library(vilc::${ARG_NAME} ALIAS ${ARG_NAME})
  if(NOT export_name STREQUAL ARG_NAME)
    add_library(vilc::${export_name} ALIAS ${ARG_NAME})
  endif()
  set_target_properties(${ARG_NAME} PROPERTIES EXPORT_NAME ${export_name})
  target_include_directories(${ARG_NAME} PUBLIC $<BUILD_INTERFACE:${VILC_SOURCE_ROOT}/src>
                                                $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${ARG_NAME} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  vilc_set_warnings(${ARG_NAME})
  install(TARGETS ${ARG_NAME} EXPORT ${VILC_EXPORT_SET}
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT devel
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT devel)
  vilc_install_headers()
endfunction()

# vilc_add_test(NAME name SRCS ... DEPS ... [LABELS label...] [SLOW_TESTS pattern...]
#               [GROUPED_TESTS pattern...]):
# one gtest executable, registered with ctest, its cases labelled `fast` (or
# LABELS). SLOW_TESTS are gtest filter patterns (Suite.Case, Suite.*) of the
# cases that are labelled `slow` instead: whole rendered runs and the like,
# which `scripts/test` skips unless given --all. GROUPED_TESTS are the
# patterns of cases that share a fixture built once per process (rendered
# views of the cell), across suites: they run as one ctest test,
# `name.grouped`, so that the fixture is built once. The other cases run as
# one ctest test per suite (one process each), the slow ones one per case.
function(vilc_add_test)
  if(NOT VILC_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "NAME" "SRCS;DEPS;LABELS;SLOW_TESTS;GROUPED_TESTS" ${ARGN})
  if(NOT ARG_LABELS)
    set(ARG_LABELS fast)
  endif()
  add_executable(${ARG_NAME} ${ARG_SRCS})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS} GTest::gmock GTest::gtest_main)
  target_compile_definitions(${ARG_NAME} PRIVATE VILC_SOURCE_DIR="${VILC_SOURCE_ROOT}")
  vilc_set_warnings(${ARG_NAME})
  # The cases that are neither slow nor grouped: one ctest test per suite
  # (cmake/VilcDiscoverSuites.cmake says why), listed after each build.
  set(excluded ${ARG_SLOW_TESTS} ${ARG_GROUPED_TESTS})
  list(JOIN excluded ":" excluded_filter)
  list(JOIN ARG_LABELS "," labels)
  set(suites_file ${CMAKE_CURRENT_BINARY_DIR}/${ARG_NAME}_suites.cmake)
  add_custom_command(TARGET ${ARG_NAME} POST_BUILD
    COMMAND ${CMAKE_COMMAND} -D TEST_EXECUTABLE=$<TARGET_FILE:${ARG_NAME}>
            -D PREFIX=${ARG_NAME} -D OUTPUT=${suites_file} -D LABELS=${labels} -D EXCLUDE=${excluded_filter}
            -D WORKING_DIRECTORY=${CMAKE_CURRENT_BINARY_DIR}
            -P ${VILC_SOURCE_ROOT}/cmake/VilcDiscoverSuites.cmake
    BYPRODUCTS ${suites_file}
    VERBATIM)
  set(include_file ${CMAKE_CURRENT_BINARY_DIR}/${ARG_NAME}_include.cmake)
  file(WRITE ${include_file}
       "if(EXISTS [==[${suites_file}]==])\n"
       "  include([==[${suites_file}]==])\n"
       "else()\n"
       "  add_test([==[${ARG_NAME}_NOT_BUILT]==] [==[${ARG_NAME}_NOT_BUILT]==])\n"
       "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${include_file})
  if(ARG_SLOW_TESTS)
    list(JOIN ARG_SLOW_TESTS ":" slow_filter)
    gtest_discover_tests(${ARG_NAME} DISCOVERY_TIMEOUT 60 TEST_FILTER "${slow_filter}"
                         PROPERTIES LABELS slow)
  endif()
  if(ARG_GROUPED_TESTS)
    list(JOIN ARG_GROUPED_TESTS ":" grouped_filter)
    if(ARG_SLOW_TESTS)
      string(APPEND grouped_filter "-${slow_filter}")
    endif()
    add_test(NAME ${ARG_NAME}.grouped COMMAND ${ARG_NAME} --gtest_filter=${grouped_filter})
    set_tests_properties(${ARG_NAME}.grouped PROPERTIES LABELS "${ARG_LABELS}")
  endif()
endfunction()
