# Installation (cmake --install) and the Debian packages (cpack -G DEB).
#
#   bin/vilc                          the command line           (component runtime)
#   share/vilc/configs/               the shipped configurations (runtime)
#   share/doc/vilc/                   README and docs/           (runtime)
#   include/vilc/<module>/*.h         public headers             (devel)
#   lib/libvilc_*.a                   every vilc_add_library     (devel)
#   lib/cmake/vilc/                   find_package(vilc)         (devel)
#
# An installed vilc finds share/vilc/configs beside its bin/ at run time
# (src/vilc/util/config_dir.h), so the prefix can be moved.

include(CMakePackageConfigHelpers)

set(VILC_INSTALL_CONFIGDIR ${CMAKE_INSTALL_DATADIR}/vilc/configs)

if(TARGET vilc)
  install(TARGETS vilc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
endif()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/configs/ DESTINATION ${VILC_INSTALL_CONFIGDIR}
        COMPONENT runtime)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR}
        COMPONENT runtime)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs
        COMPONENT runtime)

install(EXPORT ${VILC_EXPORT_SET} NAMESPACE vilc:: DESTINATION ${VILC_INSTALL_CMAKEDIR}
        COMPONENT devel)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/vilcConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/vilcConfig.cmake
                              INSTALL_DESTINATION ${VILC_INSTALL_CMAKEDIR}
                              PATH_VARS VILC_INSTALL_CONFIGDIR)
# 0.x: a minor version may break the interface.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/vilcConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/vilcConfig.cmake ${PROJECT_BINARY_DIR}/vilcConfigVersion.cmake
        DESTINATION ${VILC_INSTALL_CMAKEDIR} COMPONENT devel)

# Two Debian packages: vilc (the program and its configurations; the shared
# libraries it needs found by dpkg-shlibdeps) and vilc-dev (headers, static
# libraries and the CMake package, with the -dev packages of the libraries'
# dependencies).
set(VILC_PACKAGE_MAINTAINER "vilc maintainers <vilc@localhost>"
    CACHE STRING "Maintainer field of the Debian packages")
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME vilc)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT ${VILC_PACKAGE_MAINTAINER})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Vision-based iterative learning control for robots")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL runtime devel)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME vilc)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SECTION science)
# `vilc snr-study` and the reports plot with gnuplot when it is there.
set(CPACK_DEBIAN_RUNTIME_PACKAGE_RECOMMENDS gnuplot-nox)
# CPack puts CPACK_PACKAGE_DESCRIPTION_SUMMARY first (the synopsis of both
# packages) and indents these lines by one space.
set(CPACK_DEBIAN_RUNTIME_DESCRIPTION
    "vilc makes an industrial robot repeat a task more accurately with an
eye-in-hand camera: visual odometry against reference images, inverse
kinematics and an iterative learning controller correct the commanded
joint waypoints run after run. With the simulated thesis cell (vilc demo)
and the file workflow of a real cell.")
set(CPACK_DEBIAN_DEVEL_PACKAGE_NAME vilc-dev)
set(CPACK_DEBIAN_DEVEL_PACKAGE_SECTION libdevel)
set(CPACK_DEBIAN_DEVEL_PACKAGE_DEPENDS
    "vilc (= ${PROJECT_VERSION}), libeigen3-dev, libceres-dev, libtbb-dev, libopencv-dev,
     libosmesa6-dev, pkg-config, libyaml-cpp-dev, nlohmann-json3-dev, libcli11-dev,
     libspdlog-dev, libfmt-dev, liburdfdom-dev, libaravis-dev, librosbag-storage-dev,
     libroscpp-core-dev, libroscpp-dev, libcurl4-openssl-dev, libssl-dev, libcpp-httplib-dev,
     zlib1g-dev")
string(REGEX REPLACE "[ \n]+" " " CPACK_DEBIAN_DEVEL_PACKAGE_DEPENDS
       "${CPACK_DEBIAN_DEVEL_PACKAGE_DEPENDS}")
set(CPACK_DEBIAN_DEVEL_DESCRIPTION
    "The development files of vilc: headers, static libraries and the CMake
package, for find_package(vilc) and vilc::odometry, vilc::ilc, vilc::sim, ...")
include(CPack)
