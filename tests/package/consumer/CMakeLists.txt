# A separate project that uses an installed vgrip through find_package.
cmake_minimum_required(VERSION 3.25)
project(vgrip_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(vgrip 0.1 REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE vgrip::grip vgrip::stereo vgrip::nodes vgrip::calib)
