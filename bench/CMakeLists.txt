# The math benchmark behind `vgrip bench math`: vgrip routines timed next to their OpenCV/Eigen peers.
add_library(vgrip_bench STATIC math_bench.cpp calib_bench.cpp lcm_bench.cpp sim_bench.cpp conveyor_bench.cpp tracker_bench.cpp rsi_bench.cpp timing.cpp)
target_include_directories(vgrip_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vgrip_bench
  PUBLIC CLI11::CLI11
  PRIVATE vgrip::stereo vgrip::pose vgrip::grip vgrip::calib vgrip::msgs vgrip::rsi vgrip::sim vgrip::demo vgrip::vision PkgConfig::APRILTAG ${VISP_LIBRARIES} opencv_core opencv_calib3d nlohmann_json::nlohmann_json)
