# The cell behind the loop: robot and camera driver interfaces and their
# implementations (docs/design.md, "drivers").
vilc_add_library(NAME vilc_drivers
  SRCS driver.cc sim_driver.cc files_driver.cc cell.cc
  DEPS vilc_session vilc_sim vilc_camera vilc_robot vilc_geometry vilc_util ${OpenCV_LIBS})
