# libFuzzer targets (configure with -DVGRIP_FUZZ=ON and clang, the `fuzz` preset): the decode-and-validate
# path of every message type, the hand-eye dataset reader, the --config YAML reader and the KUKA frame
# parser, the RSI datagram scanner. Each is a ctest that runs its fuzzer VGRIP_FUZZ_SECONDS on a copy of its seed corpus
# (corpus/<name>/) and fails on any finding (crash, sanitizer report, leak, timeout).
find_package(CLI11 REQUIRED)
set(VGRIP_FUZZ_SECONDS 60 CACHE STRING "seconds each fuzz test runs")
add_custom_target(vgrip_fuzz)

function(vgrip_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;DEPS;DEFS" ${ARGN})
  add_executable(fuzz_${name} ${F_SOURCES})
  target_link_libraries(fuzz_${name} PRIVATE ${F_DEPS})
  target_compile_definitions(fuzz_${name} PRIVATE ${F_DEFS})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(vgrip_fuzz fuzz_${name})
  add_test(NAME "fuzz: ${name}"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:fuzz_${name}> ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
            ${CMAKE_CURRENT_BINARY_DIR}/work/${name} ${VGRIP_FUZZ_SECONDS})
  math(EXPR limit "${VGRIP_FUZZ_SECONDS} + 120")
  set_tests_properties("fuzz: ${name}" PROPERTIES TIMEOUT ${limit} LABELS fuzz)
endfunction()

foreach(t image_t stereo_image_t arm_status_t arm_command_t features_t grip_status_t health_t sim_truth_t step_ack_t conveyor_t cell_t)
  vgrip_fuzzer(${t} SOURCES fuzz_message.cpp DEPS vgrip::msgs DEFS VGRIP_FUZZ_TYPE=${t})
endforeach()
vgrip_fuzzer(dataset SOURCES fuzz_dataset.cpp DEPS vgrip::calib)
vgrip_fuzzer(kuka SOURCES fuzz_kuka.cpp DEPS vgrip::geometry)
vgrip_fuzzer(rsi SOURCES fuzz_rsi.cpp DEPS vgrip::rsi)
vgrip_fuzzer(config SOURCES fuzz_config.cpp ${PROJECT_SOURCE_DIR}/src/apps/yaml_config.cpp DEPS CLI11::CLI11 yaml-cpp)
target_include_directories(fuzz_config PRIVATE ${PROJECT_SOURCE_DIR}/src/apps)
