# The cell behind the loop: robot and camera driver interfaces and their
# implementations (docs/design.md, "drivers").
# aravis (GenICam / GigE Vision cameras) is linked into this library alone, by
# its library paths so that the installed export needs no pkg-config target.
pkg_check_modules(ARAVIS REQUIRED aravis-0.8)
# Universal Robots (CB3, e-Series): RTDE, secondary interface and dashboard
# clients over POSIX sockets, the URScript generator, the driver.
set(VILC_DRIVERS_UR_SRCS ur_rtde.cc ur_script.cc ur_driver.cc)
vilc_add_library(NAME vilc_drivers
  SRCS driver.cc sim_driver.cc files_driver.cc cell.cc aravis_camera.cc camera_grab.cc ros_messages.cc
    command_guard.cc controller_standin.cc ${VILC_DRIVERS_UR_SRCS} ros_driver.cc
  DEPS vilc_session vilc_sim vilc_camera vilc_robot vilc_geometry vilc_util ${OpenCV_LIBS}
  PRIVATE_DEPS ${ARAVIS_LINK_LIBRARIES})
target_include_directories(vilc_drivers SYSTEM PRIVATE ${ARAVIS_INCLUDE_DIRS})
target_compile_options(vilc_drivers PRIVATE ${ARAVIS_CFLAGS_OTHER})

# Test support: GigE Vision camera simulators on loopback, taking turns on
# the simulator's fixed UDP port 3956 (gv_camera_testing.h).
if(VILC_BUILD_TESTS)
  add_library(vilc_drivers_testing STATIC gv_camera_testing.cc)
  target_link_libraries(vilc_drivers_testing PUBLIC ${OpenCV_LIBS} PRIVATE ${ARAVIS_LINK_LIBRARIES})
  target_include_directories(vilc_drivers_testing PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_include_directories(vilc_drivers_testing SYSTEM PRIVATE ${ARAVIS_INCLUDE_DIRS})
  vilc_set_warnings(vilc_drivers_testing)
endif()

# The camera against aravis' in-process Fake camera and the GigE Vision
# simulator arv-fake-gv-camera-0.8 on loopback.
vilc_add_test(NAME vilc_drivers_aravis_test
  SRCS aravis_camera_test.cc
  DEPS vilc_drivers vilc_drivers_testing
  # A dead camera's control channel times out (some 10 s).
  SLOW_TESTS FakeGvCamera.ACameraKilledMidRunFailsTheRunNamingIt)
if(TARGET vilc_drivers_aravis_test)
  target_include_directories(vilc_drivers_aravis_test SYSTEM PRIVATE ${ARAVIS_INCLUDE_DIRS})
  target_link_libraries(vilc_drivers_aravis_test PRIVATE ${ARAVIS_LINK_LIBRARIES})
endif()

# The command guard, alone and in the controller drivers' programs (read back
# by the stand-ins' interpreters), and the stand-ins' fault plans.
vilc_add_test(NAME vilc_drivers_test
  SRCS command_guard_test.cc
  DEPS vilc_standin_abb vilc_standin_ur vilc_drivers)

# ---------------------------------------------------------------- Universal Robots
# The UR driver's JSON (command_checks.json) and the UR controller stand-in:
# the simulated cell behind RTDE, the secondary interface and the dashboard,
# with its URScript subset interpreter.
target_link_libraries(vilc_drivers PRIVATE nlohmann_json::nlohmann_json)
vilc_add_library(NAME vilc_standin_ur
  SRCS ur_standin.cc ur_script_interpreter.cc
  DEPS vilc_drivers vilc_sim)
vilc_add_test(NAME vilc_drivers_ur_test
  SRCS ur_rtde_test.cc ur_script_test.cc ur_driver_test.cc
  DEPS vilc_standin_ur vilc_drivers vilc_sim)

# --- ABB (IRC5 / OmniCore) over Robot Web Services, and its stand-in --------
# The RAPID generator, the RWS client (libcurl) and the driver go into
# vilc_drivers; the stand-in (cpp-httplib, OpenSSL's MD5 for digest
# authentication) and its RAPID interpreter into vilc_standin_abb.
# cpp-httplib is linked by its library paths and flags (private: only the
# stand-in's .cc includes it), as aravis above.
find_package(CURL REQUIRED)
find_package(OpenSSL REQUIRED)
pkg_check_modules(ABB_HTTPLIB REQUIRED cpp-httplib)
target_sources(vilc_drivers PRIVATE abb_rapid.cc abb_rws_client.cc abb_driver.cc)
target_link_libraries(vilc_drivers PRIVATE CURL::libcurl nlohmann_json::nlohmann_json)
vilc_add_library(NAME vilc_standin_abb
  SRCS abb_standin.cc abb_rapid_interpreter.cc abb_digest.cc
  DEPS vilc_drivers vilc_sim
  PRIVATE_DEPS ${ABB_HTTPLIB_LINK_LIBRARIES} OpenSSL::Crypto nlohmann_json::nlohmann_json)
target_compile_options(vilc_standin_abb PRIVATE ${ABB_HTTPLIB_CFLAGS_OTHER})
vilc_add_test(NAME vilc_drivers_abb_test
  SRCS abb_rapid_test.cc abb_driver_test.cc
  DEPS vilc_standin_abb vilc_drivers)

# Sessions as ROS 1 bags (ros_bag.h): Debian's rosbag_storage and the ROS 1
# message headers, linked into vilc_rosbag_io alone, by their library paths
# (their CMake configs need catkin). The message headers do not compile as
# C++20, so ros_bag_io.cc, the only file that includes them, is a C++17
# library of its own (in the unity build like the others, so that the
# compilation database lists no C++17 entry among the sources that clang
# tools would take the flags of other files from).
find_path(VILC_ROSBAG_INCLUDE_DIR rosbag/bag.h REQUIRED)
find_path(VILC_PLUGINLIB_INCLUDE_DIR pluginlib/class_loader.hpp PATH_SUFFIXES pluginlib REQUIRED)
find_path(VILC_CLASS_LOADER_INCLUDE_DIR class_loader/class_loader.hpp PATH_SUFFIXES class_loader
          REQUIRED)
find_path(VILC_RCUTILS_INCLUDE_DIR rcutils/types.h PATH_SUFFIXES rcutils REQUIRED)
find_path(VILC_RCPPUTILS_INCLUDE_DIR rcpputils/shared_library.hpp PATH_SUFFIXES rcpputils REQUIRED)
find_path(VILC_AMENT_INDEX_INCLUDE_DIR ament_index_cpp/get_resource.hpp
          PATH_SUFFIXES ament_index_cpp REQUIRED)
set(vilc_rosbag_libs)
foreach(lib rosbag_storage roscpp_serialization rostime cpp_common console_bridge boost_filesystem)
  find_library(VILC_ROS_${lib}_LIBRARY ${lib} REQUIRED)
  list(APPEND vilc_rosbag_libs ${VILC_ROS_${lib}_LIBRARY})
endforeach()
vilc_add_library(NAME vilc_rosbag_io
  SRCS ros_bag_io.cc
  PRIVATE_DEPS ${vilc_rosbag_libs})
set_target_properties(vilc_rosbag_io PROPERTIES CXX_STANDARD 17)
target_include_directories(vilc_rosbag_io SYSTEM PRIVATE
  ${VILC_PLUGINLIB_INCLUDE_DIR} ${VILC_CLASS_LOADER_INCLUDE_DIR} ${VILC_RCUTILS_INCLUDE_DIR}
  ${VILC_RCPPUTILS_INCLUDE_DIR} ${VILC_AMENT_INDEX_INCLUDE_DIR})

# The link to a ROS 1 graph (ros_link.h): roscpp, C++17 like vilc_rosbag_io
# and for the same reason, linked by library paths (roscpp's CMake config
# needs catkin).
find_path(VILC_ROSCPP_INCLUDE_DIR ros/node_handle.h REQUIRED)
find_path(VILC_STD_SRVS_INCLUDE_DIR std_srvs/Trigger.h REQUIRED)
set(vilc_roscpp_libs)
foreach(lib roscpp rosconsole roscpp_serialization rostime xmlrpcpp cpp_common boost_system
            boost_thread boost_chrono)
  find_library(VILC_ROS_${lib}_LIBRARY ${lib} REQUIRED)
  list(APPEND vilc_roscpp_libs ${VILC_ROS_${lib}_LIBRARY})
endforeach()
vilc_add_library(NAME vilc_ros_io
  SRCS ros_link.cc
  PRIVATE_DEPS ${vilc_roscpp_libs})
set_target_properties(vilc_ros_io PROPERTIES CXX_STANDARD 17)
target_link_libraries(vilc_drivers PRIVATE vilc_ros_io)
vilc_add_library(NAME vilc_rosbag
  SRCS ros_bag.cc ros_bag_import.cc
  DEPS vilc_drivers vilc_experiment vilc_session vilc_camera vilc_robot vilc_geometry vilc_util
       ${OpenCV_LIBS}
  PRIVATE_DEPS vilc_rosbag_io yaml-cpp nlohmann_json::nlohmann_json)

# The learning loop as a ROS 1 node (ros_node.h).
vilc_add_library(NAME vilc_ros
  SRCS ros_node.cc
  DEPS vilc_drivers vilc_experiment vilc_session vilc_util
  PRIVATE_DEPS vilc_ros_io nlohmann_json::nlohmann_json)

# Export to a bag read back by Debian's Python rosbag, import, bad bags.
vilc_add_test(NAME vilc_rosbag_test
  SRCS ros_bag_test.cc
  DEPS vilc_rosbag vilc_rosbag_io)

# The ros drivers' trajectory, settings and checks, without a ROS graph.
vilc_add_test(NAME vilc_drivers_ros_test
  SRCS ros_driver_test.cc
  DEPS vilc_drivers)

# ---------------------------------------------------------------- the cell on ROS topics
# The simulated cell as a ROS 1 arm and camera (ros_standin.h, `vilc sim serve
# --protocol ros`), C++20 on the std-typed link; and, for tests, a ROS master
# of the test's own on a free loopback port (ros_testing.h).
vilc_add_library(NAME vilc_standin_ros
  SRCS ros_standin.cc
  DEPS vilc_ros_io vilc_drivers vilc_sim
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
if(VILC_BUILD_TESTS)
  add_library(vilc_ros_testing STATIC ros_testing.cc)
  target_link_libraries(vilc_ros_testing PUBLIC vilc_util)
  target_include_directories(vilc_ros_testing PUBLIC ${PROJECT_SOURCE_DIR}/src)
  vilc_set_warnings(vilc_ros_testing)
endif()
vilc_add_test(NAME vilc_drivers_ros_standin_test
  SRCS ros_standin_test.cc
  DEPS vilc_standin_ros vilc_ros_testing vilc_sim)

# A session through the ROS node against a ROS master, with the cell on topics
# in a process of its own (`vilc sim serve --protocol ros`).
vilc_add_test(NAME vilc_ros_node_test
  SRCS ros_node_test.cc
  DEPS vilc_ros vilc_ros_io vilc_ros_testing vilc_experiment
  SLOW_TESTS RosNodeSession.*)
if(TARGET vilc_ros_node_test)
  target_compile_definitions(vilc_ros_node_test PRIVATE VILC_BINARY="$<TARGET_FILE:vilc>")
  add_dependencies(vilc_ros_node_test vilc)
endif()
