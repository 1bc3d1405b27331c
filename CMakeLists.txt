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
option(VGRIP_FUZZ "Build the libFuzzer targets (tests/fuzz, clang) instead of the tests and the command" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core calib3d imgcodecs imgproc videoio aruco)
find_package(yaml-cpp REQUIRED)
find_package(Ceres 2 REQUIRED)
find_package(spdlog REQUIRED)
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
find_program(LCM_GEN lcm-gen REQUIRED)

add_compile_options(-Wall -Wextra -Wpedantic)
if(VGRIP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "VGRIP_FUZZ needs clang (libFuzzer): configure with the fuzz preset or CMAKE_CXX_COMPILER=clang++")
  endif()
  # Every library instrumented for coverage and sanitizers; only the fuzz targets link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  set(VGRIP_BUILD_TESTS OFF)
  set(VGRIP_BUILD_APPS OFF)
endif()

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
  SOURCES src/camera/camera.cpp src/camera/camera_io.cpp src/camera/image.cpp src/camera/clock.cpp
  PUBLIC_DEPS vgrip::geometry
  PRIVATE_DEPS opencv_core yaml-cpp)
vgrip_add_module(stereo
  SOURCES src/stereo/stereo.cpp src/stereo/epipolar_monitor.cpp
  PUBLIC_DEPS vgrip::camera)
vgrip_add_module(pose
  SOURCES src/pose/absolute_orientation.cpp src/pose/point_checks.cpp src/pose/pnp.cpp src/pose/multiview.cpp
  PUBLIC_DEPS vgrip::camera
  PRIVATE_DEPS opencv_core opencv_calib3d)
vgrip_add_module(grip
  SOURCES src/grip/grip.cpp
  PUBLIC_DEPS vgrip::geometry vgrip::pose)
vgrip_add_module(track
  SOURCES src/track/point_filter.cpp src/track/pose_filter.cpp src/track/belt_track.cpp
  PUBLIC_DEPS vgrip::geometry)
vgrip_add_module(robot
  SOURCES src/robot/arm_model.cpp src/robot/trajectory.cpp src/robot/arm_command.cpp src/robot/envelope.cpp
    src/robot/arm_controller.cpp
  PUBLIC_DEPS vgrip::geometry)

find_package(VISP REQUIRED visp_core visp_robot visp_detection visp_mbt visp_klt)
pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)
vgrip_add_module(vision
  SOURCES src/vision/render.cpp src/vision/part_model.cpp src/vision/tag_detector.cpp src/vision/tag_roi.cpp src/vision/tag_pose.cpp src/vision/tag_instances.cpp
    src/vision/model_tracker.cpp src/vision/pose_file.cpp src/vision/image_sequence.cpp src/vision/tag_layout.cpp src/vision/frame_source.cpp
  PUBLIC_DEPS vgrip::camera vgrip::stereo vgrip::pose
  PRIVATE_DEPS ${VISP_LIBRARIES} PkgConfig::APRILTAG opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio yaml-cpp)
vgrip_add_module(calib
  SOURCES src/calib/hand_eye.cpp src/calib/dataset.cpp src/calib/synth.cpp src/calib/rig_calibration.cpp
          src/calib/station_poses.cpp src/calib/station_plan.cpp src/calib/refine.cpp src/calib/refine_ga.cpp
          src/calib/calibrate.cpp src/calib/intrinsics.cpp src/calib/board_views.cpp src/calib/calib_file.cpp
  PUBLIC_DEPS vgrip::pose vgrip::stereo
  PRIVATE_DEPS Ceres::ceres yaml-cpp opencv_core opencv_calib3d opencv_imgcodecs opencv_imgproc opencv_aruco)
vgrip_add_module(verify
  SOURCES src/verify/experiment.cpp src/verify/experiment_run.cpp src/verify/report.cpp src/verify/figures.cpp
  PUBLIC_DEPS vgrip::calib
  PRIVATE_DEPS vgrip::vision nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs)

# LCM message types: C++ headers generated by lcm-gen at build time into build/gen/vgrip/*.hpp.
file(GLOB VGRIP_LCM_TYPES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/lcm_types/*.lcm)
set(VGRIP_GEN_DIR ${PROJECT_BINARY_DIR}/gen)
set(VGRIP_GEN_HEADERS "")
foreach(t ${VGRIP_LCM_TYPES})
  get_filename_component(n ${t} NAME_WE)
  list(APPEND VGRIP_GEN_HEADERS ${VGRIP_GEN_DIR}/vgrip/${n}.hpp)
endforeach()
add_custom_command(OUTPUT ${VGRIP_GEN_HEADERS}
  COMMAND ${LCM_GEN} -x --cpp-hpath ${VGRIP_GEN_DIR} ${VGRIP_LCM_TYPES}
  DEPENDS ${VGRIP_LCM_TYPES}
  COMMENT "lcm-gen: C++ headers of vgrip's message types")
add_custom_target(vgrip_lcm_headers DEPENDS ${VGRIP_GEN_HEADERS})
install(FILES ${VGRIP_GEN_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vgrip)

# A jar of the same types, so that lcm-spy decodes vgrip traffic (see README).
find_package(Java COMPONENTS Development)
find_file(LCM_JAR lcm.jar PATHS /usr/share/java NO_DEFAULT_PATH)
if(Java_JAVAC_EXECUTABLE AND Java_JAR_EXECUTABLE AND LCM_JAR)
  set(jdir ${PROJECT_BINARY_DIR}/gen-java)
  add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/vgrip_lcm_types.jar
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${jdir}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${jdir}/src ${jdir}/classes
    COMMAND ${LCM_GEN} -j --jpath ${jdir}/src ${VGRIP_LCM_TYPES}
    COMMAND sh -c "${Java_JAVAC_EXECUTABLE} -nowarn -cp ${LCM_JAR} -d ${jdir}/classes ${jdir}/src/vgrip/*.java"
    COMMAND ${Java_JAR_EXECUTABLE} cf ${PROJECT_BINARY_DIR}/vgrip_lcm_types.jar -C ${jdir}/classes .
    DEPENDS ${VGRIP_LCM_TYPES}
    COMMENT "lcm-gen -j + javac: vgrip_lcm_types.jar for lcm-spy")
  add_custom_target(vgrip_lcm_jar ALL DEPENDS ${PROJECT_BINARY_DIR}/vgrip_lcm_types.jar)
  install(FILES ${PROJECT_BINARY_DIR}/vgrip_lcm_types.jar DESTINATION ${CMAKE_INSTALL_DATADIR}/java)
else()
  message(STATUS "javac or lcm.jar not found: no vgrip_lcm_types.jar for lcm-spy")
endif()

vgrip_add_module(msgs
  SOURCES src/msgs/wire.cpp src/msgs/convert.cpp src/msgs/log_recorder.cpp src/msgs/auth.cpp src/msgs/relay.cpp src/msgs/cell.cpp ${VGRIP_GEN_HEADERS}
  PUBLIC_DEPS vgrip::geometry vgrip::camera vgrip::robot PkgConfig::LCM
  PRIVATE_DEPS OpenSSL::Crypto spdlog::spdlog)
target_include_directories(vgrip_msgs SYSTEM PUBLIC $<BUILD_INTERFACE:${VGRIP_GEN_DIR}>)
add_dependencies(vgrip_msgs vgrip_lcm_headers)
vgrip_add_module(runtime
  SOURCES src/runtime/health.cpp src/runtime/inbox.cpp src/runtime/order.cpp src/runtime/lockstep.cpp src/runtime/command_guard.cpp
  PUBLIC_DEPS vgrip::msgs
  PRIVATE_DEPS spdlog::spdlog)
vgrip_add_module(rsi
  SOURCES src/rsi/rsi_xml.cpp src/rsi/correction.cpp src/rsi/rsi_driver.cpp src/rsi/rsi_node.cpp src/rsi/rsi_record.cpp src/rsi/udp.cpp
  PUBLIC_DEPS vgrip::robot vgrip::runtime
  PRIVATE_DEPS spdlog::spdlog)
vgrip_add_module(nodes
  SOURCES src/nodes/tracker_node.cpp src/nodes/camera_node.cpp src/nodes/planner_node.cpp src/nodes/planner_predict.cpp src/nodes/planner_follow.cpp src/nodes/taught_cell.cpp src/nodes/teach_recorder.cpp
  PUBLIC_DEPS vgrip::runtime vgrip::vision vgrip::grip vgrip::track vgrip::robot
  PRIVATE_DEPS spdlog::spdlog yaml-cpp)

# The viewer (vgrip view): its page is compiled in (cmake/embed_text.cmake), three.js comes from Debian's
# libjs-three at run time, the server is websocketpp over standalone asio (header-only Debian packages).
find_package(Threads REQUIRED)
find_path(WEBSOCKETPP_INCLUDE websocketpp/server.hpp)
find_path(ASIO_INCLUDE asio.hpp)
if(NOT WEBSOCKETPP_INCLUDE OR NOT ASIO_INCLUDE)
  message(FATAL_ERROR "vgrip view needs libwebsocketpp-dev and libasio-dev (scripts/install-deps.sh installs them)")
endif()
set(VGRIP_VIEW_WEB ${PROJECT_SOURCE_DIR}/src/view/web/index.html ${PROJECT_SOURCE_DIR}/src/view/web/viewer.js)
add_custom_command(OUTPUT ${VGRIP_GEN_DIR}/view_assets.cpp ${VGRIP_GEN_DIR}/view_assets.hpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${VGRIP_GEN_DIR}/view_assets.cpp -DOUT_HPP=${VGRIP_GEN_DIR}/view_assets.hpp
    -DNAMES=index_html,viewer_js -DFILES=${PROJECT_SOURCE_DIR}/src/view/web/index.html,${PROJECT_SOURCE_DIR}/src/view/web/viewer.js
    -P ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
  DEPENDS ${VGRIP_VIEW_WEB} ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
  COMMENT "the viewer's page, compiled in")
vgrip_add_module(view
  SOURCES src/view/cell_view.cpp src/view/scene.cpp src/view/log_player.cpp src/view/plot_history.cpp src/view/server.cpp src/view/live.cpp ${VGRIP_GEN_DIR}/view_assets.cpp
  PUBLIC_DEPS vgrip::msgs vgrip::runtime vgrip::robot vgrip::camera
  PRIVATE_DEPS nlohmann_json::nlohmann_json spdlog::spdlog Threads::Threads)
target_include_directories(vgrip_view SYSTEM PRIVATE ${WEBSOCKETPP_INCLUDE} ${ASIO_INCLUDE})

add_subdirectory(sim)
add_subdirectory(demo)

if(VGRIP_BUILD_APPS)
  find_package(CLI11 REQUIRED)
  find_package(nlohmann_json 3 REQUIRED)
  add_subdirectory(bench)
  add_executable(vgrip src/apps/vgrip_main.cpp src/apps/frame_command.cpp src/apps/calibrate_command.cpp
    src/apps/calibrate_camera_command.cpp src/apps/sim_command.cpp src/apps/demo_command.cpp src/apps/planner_command.cpp src/apps/yaml_config.cpp
    src/apps/tracker_command.cpp src/apps/node_runner.cpp src/apps/cell_files.cpp src/apps/verify_command.cpp
    src/apps/bus_key_args.cpp src/apps/envelope_args.cpp src/apps/relay_command.cpp src/apps/rsi_command.cpp src/apps/track_command.cpp
    src/apps/camera_command.cpp src/apps/view_command.cpp)
  target_link_libraries(vgrip PRIVATE vgrip::geometry vgrip::calib vgrip::verify vgrip::sim vgrip::demo vgrip::rsi vgrip::view vgrip_bench CLI11::CLI11
    nlohmann_json::nlohmann_json yaml-cpp opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)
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
if(VGRIP_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()
