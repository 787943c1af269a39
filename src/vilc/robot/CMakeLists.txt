vilc_add_library(NAME vilc_robot
  SRCS kinematic_model.cc irb120.cc urdf_model.cc inverse_kinematics.cc arm_configuration.cc rig.cc joint_table.cc
       kinematics_text.cc ik_report.cc
  DEPS vilc_geometry vilc_util
  PRIVATE_DEPS urdfdom::urdfdom_model yaml-cpp nlohmann_json::nlohmann_json)
target_include_directories(vilc_robot PRIVATE ${urdfdom_INCLUDE_DIRS})

vilc_add_test(NAME vilc_robot_test
  SRCS kinematic_model_test.cc kdl_reference_test.cc urdf_model_test.cc
       inverse_kinematics_test.cc arm_configuration_test.cc rig_test.cc joint_table_test.cc
       kinematics_text_test.cc ik_report_test.cc
  DEPS vilc_robot orocos-kdl yaml-cpp)
if(TARGET vilc_robot_test)
  target_include_directories(vilc_robot_test PRIVATE ${orocos_kdl_INCLUDE_DIRS})
endif()
