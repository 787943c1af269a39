# Benchmarks (Google Benchmark). KDL is linked only here and in tests, as a baseline.
add_executable(ik_benchmark ik_benchmark.cc)
target_link_libraries(ik_benchmark PRIVATE vilc_robot orocos-kdl benchmark::benchmark)
target_include_directories(ik_benchmark PRIVATE ${orocos_kdl_INCLUDE_DIRS})
vilc_set_warnings(ik_benchmark)

add_executable(kinematics_benchmark kinematics_benchmark.cc)
target_link_libraries(kinematics_benchmark PRIVATE vilc_robot benchmark::benchmark benchmark::benchmark_main)
vilc_set_warnings(kinematics_benchmark)

add_executable(render_benchmark render_benchmark.cc)
target_link_libraries(render_benchmark PRIVATE vilc_sim benchmark::benchmark benchmark::benchmark_main)
target_compile_definitions(render_benchmark PRIVATE VILC_SOURCE_DIR="${VILC_SOURCE_ROOT}")
vilc_set_warnings(render_benchmark)

# Prints JSON (not Google Benchmark): map accuracy and build time on a
# simulated thesis run; see the file header.
add_executable(map_benchmark map_benchmark.cc)
target_link_libraries(map_benchmark PRIVATE vilc_mapping vilc_sim nlohmann_json::nlohmann_json TBB::tbb)
target_compile_definitions(map_benchmark PRIVATE VILC_SOURCE_DIR="${VILC_SOURCE_ROOT}")
vilc_set_warnings(map_benchmark)
add_executable(odometry_benchmark odometry_benchmark.cc)
target_link_libraries(odometry_benchmark PRIVATE vilc_sim_study vilc_odometry vilc_sim vilc_robot benchmark::benchmark)
target_compile_definitions(odometry_benchmark PRIVATE VILC_SOURCE_DIR="${VILC_SOURCE_ROOT}")
vilc_set_warnings(odometry_benchmark)

add_executable(odometry_sim_report odometry_sim_report.cc)
target_link_libraries(odometry_sim_report PRIVATE vilc_sim_study vilc_odometry vilc_sim vilc_robot TBB::tbb nlohmann_json::nlohmann_json)
target_compile_definitions(odometry_sim_report PRIVATE VILC_SOURCE_DIR="${VILC_SOURCE_ROOT}")
vilc_set_warnings(odometry_sim_report)

# Prints JSON: software-trigger latency of the aravis driver against aravis'
# GigE Vision camera simulator on loopback (needs the tests' simulator support).
if(TARGET vilc_drivers_testing)
  add_executable(trigger_latency_benchmark trigger_latency_benchmark.cc)
  target_link_libraries(trigger_latency_benchmark PRIVATE vilc_drivers vilc_drivers_testing
                        nlohmann_json::nlohmann_json)
  target_compile_definitions(trigger_latency_benchmark PRIVATE VILC_SOURCE_DIR="${VILC_SOURCE_ROOT}")
  vilc_set_warnings(trigger_latency_benchmark)
endif()
