# The simulated cell (Bullet, double precision): world, arm controller, cameras, the simulator node. Only this
# library sees Bullet; it stands apart from the planner and the tracker (it links runtime, never nodes).
pkg_check_modules(BULLET64 REQUIRED IMPORTED_TARGET bullet-float64)
add_library(vgrip_sim src/world.cpp src/stereo_camera.cpp src/sim_node.cpp src/scenario.cpp src/rsi_controller.cpp)
add_library(vgrip::sim ALIAS vgrip_sim)
set_target_properties(vgrip_sim PROPERTIES EXPORT_NAME sim)
target_include_directories(vgrip_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(vgrip_sim PUBLIC vgrip::robot vgrip::vision vgrip::runtime vgrip::rsi PRIVATE PkgConfig::BULLET64 spdlog::spdlog)
install(TARGETS vgrip_sim EXPORT vgripTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/vgrip/sim DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vgrip)
