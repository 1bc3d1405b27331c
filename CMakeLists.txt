cmake_minimum_required(VERSION 3.25)
project(vgrip VERSION 0.1.0 DESCRIPTION "Vision-guided gripping of moving parts" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VGRIP_BUILD_TESTS "Build the Catch2 tests" ON)
option(VGRIP_BUILD_APPS "Build the vgrip command" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core calib3d imgcodecs)
find_package(yaml-cpp REQUIRED)
find_package(Ceres 2 REQUIRED)

add_compile_options(-Wall -Wextra -Wpedantic)

# vgrip_add_module(NAME SOURCES ... PUBLIC_DEPS ... PRIVATE_DEPS ...): one library per module,
# exported as vgrip::NAME, headers under include/vgrip/NAME.
function(vgrip_add_module name)
  cmake_parse_arguments(M "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(vgrip_${name} ${M_SOURCES})
  add_library(vgrip::${name} ALIAS vgrip_${name})
  set_target_properties(vgrip_${name} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME vgrip_${name})
  target_include_directories(vgrip_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(vgrip_${name} PUBLIC ${M_PUBLIC_DEPS} PRIVATE ${M_PRIVATE_DEPS})
  install(TARGETS vgrip_${name} EXPORT vgripTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY include/vgrip/${name} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vgrip)
endfunction()

vgrip_add_module(geometry
  SOURCES src/geometry/transform.cpp src/geometry/rotation.cpp src/geometry/se3.cpp src/geometry/kuka.cpp
  PUBLIC_DEPS Eigen3::Eigen)
vgrip_add_module(camera
  SOURCES src/camera/camera.cpp src/camera/camera_io.cpp
  PUBLIC_DEPS vgrip::geometry
  PRIVATE_DEPS opencv_core yaml-cpp)
vgrip_add_module(stereo
  SOURCES src/stereo/stereo.cpp src/stereo/epipolar_monitor.cpp
  PUBLIC_DEPS vgrip::camera)
vgrip_add_module(pose
  SOURCES src/pose/absolute_orientation.cpp src/pose/point_checks.cpp src/pose/pnp.cpp
  PUBLIC_DEPS vgrip::camera
  PRIVATE_DEPS opencv_core opencv_calib3d)
vgrip_add_module(grip
  SOURCES src/grip/grip.cpp
  PUBLIC_DEPS vgrip::geometry vgrip::pose)
vgrip_add_module(calib
  SOURCES src/calib/hand_eye.cpp src/calib/dataset.cpp src/calib/synth.cpp src/calib/rig_calibration.cpp
          src/calib/refine.cpp
  PUBLIC_DEPS vgrip::pose vgrip::stereo
  PRIVATE_DEPS Ceres::ceres yaml-cpp opencv_core opencv_calib3d opencv_imgcodecs)

if(VGRIP_BUILD_APPS)
  find_package(CLI11 REQUIRED)
  find_package(nlohmann_json 3 REQUIRED)
  add_subdirectory(bench)
  add_executable(vgrip src/apps/vgrip_main.cpp src/apps/frame_command.cpp src/apps/calibrate_command.cpp)
  target_link_libraries(vgrip PRIVATE vgrip::geometry vgrip::calib vgrip_bench CLI11::CLI11
    nlohmann_json::nlohmann_json yaml-cpp)
  install(TARGETS vgrip RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# find_package(vgrip) support.
install(EXPORT vgripTargets NAMESPACE vgrip:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vgrip)
configure_package_config_file(cmake/vgripConfig.cmake.in ${PROJECT_BINARY_DIR}/vgripConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vgrip)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/vgripConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/vgripConfig.cmake ${PROJECT_BINARY_DIR}/vgripConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vgrip)

if(VGRIP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
