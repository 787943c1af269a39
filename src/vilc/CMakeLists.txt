add_subdirectory(util)
add_subdirectory(geometry)
add_subdirectory(robot)
add_subdirectory(app)
