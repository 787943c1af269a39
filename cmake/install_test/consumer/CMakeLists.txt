# A project outside the vilc tree that uses an installed vilc (install_test.sh).
cmake_minimum_required(VERSION 3.25)
project(vilc_consumer LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(vilc 0.1 REQUIRED)

add_executable(vilc_consumer consumer.cc)
target_link_libraries(vilc_consumer PRIVATE vilc::odometry)
target_compile_options(vilc_consumer PRIVATE -Wall -Wextra -Werror)
# The shipped configurations of the installed package.
target_compile_definitions(vilc_consumer PRIVATE VILC_INSTALLED_CONFIG_DIR="${vilc_CONFIG_DIR}")
