# The simulated cell (Bullet, double precision). Only this library sees Bullet.
pkg_check_modules(BULLET64 REQUIRED IMPORTED_TARGET bullet-float64)
add_library(vgrip_sim src/world.cpp src/stereo_camera.cpp src/arm_controller.cpp src/sim_node.cpp src/scenario.cpp)
add_library(vgrip::sim ALIAS vgrip_sim)
set_target_properties(vgrip_sim PROPERTIES EXPORT_NAME sim)
target_include_directories(vgrip_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(vgrip_sim PUBLIC vgrip::robot vgrip::vision vgrip::nodes PRIVATE PkgConfig::BULLET64)
install(TARGETS vgrip_sim EXPORT vgripTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/vgrip/sim DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vgrip)

# The conveyor demo: the cell, teaching, the run, its report and pictures.
find_package(nlohmann_json 3 REQUIRED)
add_library(vgrip_demo src/conveyor_demo.cpp src/demo_drawing.cpp src/demo_buses.cpp src/demo_pictures.cpp)
add_library(vgrip::demo ALIAS vgrip_demo)
set_target_properties(vgrip_demo PROPERTIES EXPORT_NAME demo)
target_link_libraries(vgrip_demo PUBLIC vgrip::sim PRIVATE opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio
  nlohmann_json::nlohmann_json yaml-cpp)
install(TARGETS vgrip_demo EXPORT vgripTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
