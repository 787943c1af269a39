# Helpers to declare one library per pipeline stage and its tests (COLMAP-style).

set(VILC_SOURCE_ROOT ${CMAKE_SOURCE_DIR})

function(vilc_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow
                                           -Wnon-virtual-dtor -Wold-style-cast)
  if(VILC_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

if(VILC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  add_compile_definitions(VILC_SANITIZED=1)
endif()

# vilc_add_library(NAME name SRCS ... DEPS ... [PRIVATE_DEPS ...])
function(vilc_add_library)
  cmake_parse_arguments(ARG "" "NAME" "SRCS;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${ARG_NAME} ${ARG_SRCS})
  add_library(vilc::${ARG_NAME} ALIAS ${ARG_NAME})
  target_include_directories(${ARG_NAME} PUBLIC ${VILC_SOURCE_ROOT}/src)
  target_link_libraries(${ARG_NAME} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  vilc_set_warnings(${ARG_NAME})
endfunction()

# vilc_add_test(NAME name SRCS ... DEPS ...): one gtest executable, registered with ctest.
function(vilc_add_test)
  if(NOT VILC_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "NAME" "SRCS;DEPS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SRCS})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS} GTest::gmock GTest::gtest_main)
  target_compile_definitions(${ARG_NAME} PRIVATE VILC_SOURCE_DIR="${VILC_SOURCE_ROOT}")
  vilc_set_warnings(${ARG_NAME})
  gtest_discover_tests(${ARG_NAME} DISCOVERY_TIMEOUT 60)
endfunction()
