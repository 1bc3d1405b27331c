find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(vgrip_test_main STATIC support/catch_main.cpp)
target_link_libraries(vgrip_test_main PUBLIC Catch2::Catch2)
target_include_directories(vgrip_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# vgrip_add_test(module SOURCES ... DEPS ... [SCENARIOS | ONLY_SCENARIOS] [SCENARIO_TIMEOUT s]): one Catch2
# executable per module, each TEST_CASE a ctest. A test case tagged [scenario] (it runs the simulated cell, or
# renders and detects whole scenes) gets the ctest label `scenario` and SCENARIO_TIMEOUT; every other one is a
# `unit` test: one process, well under 10 s. SCENARIOS: the module has both; ONLY_SCENARIOS: only those.
# Each ctest runs its case with `-w NoTests`: a name ctest cannot pass back to Catch intact (a ';' splits
# it into two list items) runs nothing and fails, instead of passing without a check.
function(vgrip_add_test module)
  cmake_parse_arguments(T "SCENARIOS;ONLY_SCENARIOS" "SCENARIO_TIMEOUT" "SOURCES;DEPS" ${ARGN})
  if(NOT T_SCENARIO_TIMEOUT)
    set(T_SCENARIO_TIMEOUT 300)
  endif()
  add_executable(test_${module} ${T_SOURCES})
  target_link_libraries(test_${module} PRIVATE vgrip_test_main ${T_DEPS})
  if(NOT T_ONLY_SCENARIOS)
    catch_discover_tests(test_${module} TEST_PREFIX "${module}: " TEST_SPEC "~[scenario]" EXTRA_ARGS -w NoTests
      PROPERTIES LABELS unit TIMEOUT 60)
  endif()
  if(T_SCENARIOS OR T_ONLY_SCENARIOS)
    catch_discover_tests(test_${module} TEST_PREFIX "${module}: " TEST_SPEC "[scenario]" EXTRA_ARGS -w NoTests
      PROPERTIES LABELS scenario TIMEOUT ${T_SCENARIO_TIMEOUT})
  endif()
endfunction()

vgrip_add_test(geometry SOURCES geometry/rotation_test.cpp geometry/transform_test.cpp geometry/kuka_test.cpp
  DEPS vgrip::geometry)
vgrip_add_test(camera SOURCES camera/camera_test.cpp camera/camera_io_test.cpp
  DEPS vgrip::camera opencv_core opencv_calib3d)
vgrip_add_test(stereo SOURCES stereo/triangulation_test.cpp stereo/epipolar_test.cpp
  DEPS vgrip::stereo opencv_core opencv_calib3d)
vgrip_add_test(pose SOURCES pose/absolute_orientation_test.cpp pose/pnp_test.cpp
  DEPS vgrip::pose opencv_core opencv_calib3d)
vgrip_add_test(grip SOURCES grip/grip_test.cpp DEPS vgrip::grip vgrip::stereo)
vgrip_add_test(calib SCENARIOS SOURCES calib/hand_eye_test.cpp calib/rig_calibration_test.cpp calib/calibrate_test.cpp
  calib/intrinsics_test.cpp calib/station_plan_test.cpp calib/board_turn_test.cpp
  DEPS vgrip::calib vgrip::vision opencv_core opencv_calib3d opencv_imgcodecs opencv_imgproc opencv_aruco yaml-cpp)
vgrip_add_test(track SOURCES track/point_filter_test.cpp track/pose_filter_test.cpp track/belt_track_test.cpp DEPS vgrip::track)
vgrip_add_test(robot SOURCES robot/arm_model_test.cpp robot/trajectory_test.cpp robot/envelope_test.cpp robot/arm_controller_test.cpp DEPS vgrip::robot)
vgrip_add_test(rsi SOURCES rsi/rsi_xml_test.cpp rsi/correction_test.cpp rsi/rsi_driver_test.cpp rsi/rsi_node_test.cpp rsi/rsi_alloc_test.cpp rsi/rsi_replay_test.cpp rsi/rsi_record_test.cpp rsi/udp_test.cpp DEPS vgrip::rsi)
target_compile_definitions(test_rsi PRIVATE VGRIP_RSI_DATA="${CMAKE_CURRENT_SOURCE_DIR}/rsi/data")
# The vision tests render their images with the simulated cameras (sim's StereoCamera).
vgrip_add_test(vision SOURCES vision/render_test.cpp vision/tag_detector_test.cpp vision/part_model_test.cpp
    vision/tag_pose_test.cpp vision/tag_instances_test.cpp vision/model_tracker_test.cpp vision/visp_camera_xml_test.cpp vision/visp_data_test.cpp
    vision/visp_cube_test.cpp vision/tag_layout_test.cpp
  DEPS vgrip::vision vgrip::sim vgrip::nodes ${VISP_LIBRARIES})
vgrip_add_test(verify SCENARIOS SOURCES verify/experiment_test.cpp DEPS vgrip::verify)
vgrip_add_test(msgs SOURCES msgs/wire_test.cpp msgs/auth_test.cpp msgs/relay_test.cpp DEPS vgrip::msgs)
vgrip_add_test(view SCENARIOS SCENARIO_TIMEOUT 120 SOURCES view/view_test.cpp DEPS vgrip::view opencv_core opencv_calib3d nlohmann_json::nlohmann_json Threads::Threads)
target_include_directories(test_view SYSTEM PRIVATE ${WEBSOCKETPP_INCLUDE} ${ASIO_INCLUDE})
vgrip_add_test(runtime SOURCES runtime/inbox_test.cpp runtime/lockstep_test.cpp DEPS vgrip::runtime)
vgrip_add_test(nodes SOURCES nodes/taught_cell_test.cpp nodes/teach_recorder_test.cpp nodes/tracker_node_test.cpp
    nodes/planner_node_test.cpp nodes/camera_node_test.cpp
  DEPS vgrip::nodes vgrip::sim ${VISP_LIBRARIES})
vgrip_add_test(sim SCENARIOS SOURCES sim/world_test.cpp sim/stereo_camera_test.cpp sim/arm_controller_test.cpp sim/sim_node_test.cpp sim/rsi_controller_test.cpp
    sim/pipeline_test.cpp sim/scenario_test.cpp
  DEPS vgrip::sim vgrip::nodes ${VISP_LIBRARIES})
find_package(CLI11 REQUIRED)
add_executable(make_seeds fuzz/make_seeds.cpp)
target_link_libraries(make_seeds PRIVATE vgrip::msgs)
add_test(NAME "fuzz: every seed of the corpus gets the verdict its name says" COMMAND make_seeds --check ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus)
add_executable(bus_player runtime/bus_player.cpp)
target_link_libraries(bus_player PRIVATE vgrip::msgs CLI11::CLI11)
add_executable(lcm_peer runtime/lcm_peer.cpp)
target_link_libraries(lcm_peer PRIVATE vgrip::runtime CLI11::CLI11)
add_test(NAME "runtime: three processes over UDP multicast in a private network namespace"
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/runtime/multiprocess_udpm.sh $<TARGET_FILE:lcm_peer>)
set_tests_properties("runtime: three processes over UDP multicast in a private network namespace" PROPERTIES
  TIMEOUT 120 PASS_REGULAR_EXPRESSION "PASS" RUN_SERIAL TRUE)
add_executable(camera_peer nodes/camera_peer.cpp)
target_link_libraries(camera_peer PRIVATE vgrip::msgs vgrip::vision CLI11::CLI11)
add_executable(view_probe view/view_probe.cpp)
target_link_libraries(view_probe PRIVATE vgrip::view CLI11::CLI11 nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs Threads::Threads)
target_include_directories(view_probe SYSTEM PRIVATE ${WEBSOCKETPP_INCLUDE} ${ASIO_INCLUDE})
add_executable(log_frames nodes/log_frames.cpp)
target_link_libraries(log_frames PRIVATE vgrip::msgs vgrip::vision vgrip::calib CLI11::CLI11 opencv_core opencv_imgcodecs)
add_executable(render_sequence vision/render_sequence.cpp)
target_link_libraries(render_sequence PRIVATE vgrip::sim vgrip::calib CLI11::CLI11 opencv_core opencv_imgcodecs)
add_executable(render_charuco calib/render_charuco.cpp)
target_link_libraries(render_charuco PRIVATE vgrip::camera opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d opencv_aruco yaml-cpp)
add_executable(rsi_peer rsi/rsi_peer.cpp)
target_link_libraries(rsi_peer PRIVATE vgrip::rsi vgrip::msgs CLI11::CLI11)
# The shared folder beside the checkout holds the real ViSP dataset.
get_filename_component(VGRIP_SHARED_DIR ${PROJECT_SOURCE_DIR}/../shared ABSOLUTE)
target_compile_definitions(test_calib PRIVATE VGRIP_SHARED_DIR="${VGRIP_SHARED_DIR}")

if(VGRIP_BUILD_APPS)
  # The command line: exit codes and output of `vgrip frame`, and a short `vgrip bench math` run.
  add_test(NAME "apps: frame --kuka prints both A,B,C sets"
    COMMAND vgrip frame --kuka "{X 1200.5, Y -30, Z 850, A 90, B 0, C 180}")
  set_tests_properties("apps: frame --kuka prints both A,B,C sets" PROPERTIES
    PASS_REGULAR_EXPRESSION "abc_deg\\[0\\]: 90 0 180.*abc_deg\\[1\\]: -90 180 0")
  add_test(NAME "apps: frame --json at gimbal lock"
    COMMAND vgrip frame --json --kuka "{X 0, Y 0, Z 0, A 30, B 90, C 0}")
  set_tests_properties("apps: frame --json at gimbal lock" PROPERTIES
    PASS_REGULAR_EXPRESSION "\"gimbal_lock\":true")
  add_test(NAME "apps: frame --quat-wxyz" COMMAND vgrip frame --json --quat-wxyz 0 1 0 0 --xyz-mm 1 2 3)
  set_tests_properties("apps: frame --quat-wxyz" PROPERTIES
    PASS_REGULAR_EXPRESSION "\"xyz_mm\":\\[1\\.0+[0-9]*,2\\.0+[0-9]*,3\\.0+[0-9]*\\]")
  foreach(bad "{X 1, Y 2, Z 3, A 4, B 5}" "{X 1, Y 2, Z 3, A 4, B 5, C x}" "X 1 Y 2")
    add_test(NAME "apps: frame rejects ${bad}" COMMAND vgrip frame --kuka "${bad}")
    set_tests_properties("apps: frame rejects ${bad}" PROPERTIES WILL_FAIL TRUE)
  endforeach()
  add_test(NAME "apps: frame rejects a non-rigid matrix"
    COMMAND vgrip frame --matrix "2 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1")
  set_tests_properties("apps: frame rejects a non-rigid matrix" PROPERTIES WILL_FAIL TRUE)
  # calibrate: a synthetic dataset through the closed form and the least-squares refinement, end to end.
  add_test(NAME "apps: calibrate synth then hand-eye"
    COMMAND ${CMAKE_COMMAND} -E chdir ${CMAKE_CURRENT_BINARY_DIR} sh -c
      "$<TARGET_FILE:vgrip> calibrate synth --out calib-cli --poses 8 && $<TARGET_FILE:vgrip> calibrate hand-eye calib-cli/dataset.yaml --method all --refine lsq --out calib-cli/calib.yaml --report calib-cli/report.json && grep -q X_FC2 calib-cli/calib.yaml && grep -q repeatability calib-cli/report.json && grep -q 'refinement_kept.: true' calib-cli/report.json && grep -q robot_sigma_mm calib-cli/report.json && $<TARGET_FILE:vgrip> calibrate hand-eye calib-cli/dataset.yaml --stereo calib-cli/ground_truth.yaml --out calib-cli/st.yaml --report calib-cli/st.json 2> calib-cli/st.txt && grep -q 'X_C1C2 of the hand-eye frames against calib-cli/ground_truth.yaml: 0[.]' calib-cli/st.txt && grep -q stereo_agreement calib-cli/st.json && $<TARGET_FILE:vgrip> calibrate hand-eye calib-cli/dataset.yaml --refine ga --out calib-cli/ga.yaml --report calib-cli/ga.json 2> calib-cli/ga.txt && test $(grep -c 'check: refined, station' calib-cli/ga.txt) -eq 8 && grep -q '.verdict.:' calib-cli/ga.json && echo CALIB-OK")
  set_tests_properties("apps: calibrate synth then hand-eye" PROPERTIES PASS_REGULAR_EXPRESSION "CALIB-OK")
  # The real Franka set: the refinement that trusts the robot's poses is refused, in one line, exit 0.
  set(franka ${VGRIP_SHARED_DIR}/datasets/visp-franka-eih/dataset.yaml)
  add_test(NAME "apps: calibrate hand-eye on the Franka set keeps the closed form over a refinement that trusts the robot"
    COMMAND ${CMAKE_COMMAND} -E chdir ${CMAKE_CURRENT_BINARY_DIR} sh -c
      "test -f ${franka} || { echo 'SKIPPED: no dataset at ${franka}'; exit 77; }; mkdir -p franka-cli && $<TARGET_FILE:vgrip> calibrate hand-eye ${franka} --robot-as-recorded --out franka-cli/calib.yaml --report franka-cli/report.json 2> franka-cli/err.txt && grep -q '^kept the closed form daniilidis: the refinement.s target scatter is worse' franka-cli/err.txt && grep -q 'refinement_kept.: false' franka-cli/report.json && grep -q 'X_FC1' franka-cli/calib.yaml && echo FRANKA-OK")
  set_tests_properties("apps: calibrate hand-eye on the Franka set keeps the closed form over a refinement that trusts the robot"
    PROPERTIES PASS_REGULAR_EXPRESSION "FRANKA-OK" SKIP_RETURN_CODE 77)
  # calibrate camera on the Franka images: the camera file and report; a board size the images do not hold, a ChArUco board
  # without its marker side, or one the (chessboard) images do not hold: exit 2, no file.
  set(franka_images ${VGRIP_SHARED_DIR}/datasets/visp-franka-eih/images)
  add_test(NAME "apps: calibrate camera on the Franka images, and a board size they do not hold refused"
    COMMAND ${CMAKE_COMMAND} -E chdir ${CMAKE_CURRENT_BINARY_DIR} sh -c
      "test -d ${franka_images} || { echo 'SKIPPED: no images at ${franka_images}'; exit 77; }; rm -rf camera-cli && mkdir camera-cli && $<TARGET_FILE:vgrip> calibrate camera --images '${franka_images}/*.png' --cols 9 --rows 6 --square 0.0236 --fix-k3 --format ros --out camera-cli/camera.yaml --report camera-cli/report.json 2> camera-cli/err.txt && grep -q distortion_model camera-cli/camera.yaml && grep -q rms_px camera-cli/report.json && grep -q 'franka_image-8.png' camera-cli/err.txt && { $<TARGET_FILE:vgrip> calibrate camera --images '${franka_images}' --cols 8 --rows 6 --square 0.0236 --out camera-cli/bad.yaml 2> camera-cli/bad.txt; test $? -eq 2; } && grep -q 'in none of the 8 images' camera-cli/bad.txt && test ! -e camera-cli/bad.yaml && { $<TARGET_FILE:vgrip> calibrate camera --images '${franka_images}' --cols 9 --rows 6 --square 0.0236 --fix-k3 --format visp --out camera-cli/lens.xml 2> camera-cli/lens.txt; test $? -eq 2; } && grep -q 'write it as opencv or ros' camera-cli/lens.txt && test ! -e camera-cli/lens.xml && $<TARGET_FILE:vgrip> calibrate camera --images '${franka_images}' --cols 9 --rows 6 --square 0.0236 --no-distortion --format visp --out camera-cli/pinhole.xml 2> /dev/null && grep -q perspectiveProjWithoutDistortion camera-cli/pinhole.xml && { $<TARGET_FILE:vgrip> calibrate camera --images '${franka_images}' --cols 9 --rows 6 --square 0.0236 --pattern charuco --out camera-cli/ch.yaml 2> camera-cli/ch.txt; test $? -eq 2; } && grep -q 'marker side (--marker)' camera-cli/ch.txt && { $<TARGET_FILE:vgrip> calibrate camera --images '${franka_images}' --cols 9 --rows 6 --square 0.0236 --pattern charuco --marker 0.017 --dictionary 4X4_50 --out camera-cli/ch.yaml 2> camera-cli/ch.txt; test $? -eq 2; } && grep -q 'ChArUco board (inner corners) is in none of the 8 images' camera-cli/ch.txt && test ! -e camera-cli/ch.yaml && echo CAMERA-OK")
  # calibrate camera and stereo on rendered ChArUco views (some of the board out of the image): the files they
  # write hold the cameras that rendered them.
  add_test(NAME "apps: calibrate camera and stereo on rendered ChArUco views recover the cameras that rendered them"
    COMMAND ${CMAKE_COMMAND} -E chdir ${CMAKE_CURRENT_BINARY_DIR} sh -c
      "rm -rf charuco-cli && $<TARGET_FILE:render_charuco> --out charuco-cli && $<TARGET_FILE:vgrip> calibrate camera --images 'charuco-cli/c1/*.png' --cols 12 --rows 9 --square 0.03 --pattern charuco --marker 0.022 --out charuco-cli/camera1.yaml --report charuco-cli/report.json 2> charuco-cli/err.txt && grep -q 'points' charuco-cli/err.txt && $<TARGET_FILE:render_charuco> --check charuco-cli/camera1.yaml && $<TARGET_FILE:vgrip> calibrate stereo --images1 charuco-cli/c1 --images2 charuco-cli/c2 --cols 12 --rows 9 --square 0.03 --pattern charuco --marker 0.022 --dictionary 6X6_250 --out charuco-cli/rig > charuco-cli/stereo.txt 2>&1 && $<TARGET_FILE:render_charuco> --check-stereo charuco-cli/rig")
  set_tests_properties("apps: calibrate camera and stereo on rendered ChArUco views recover the cameras that rendered them"
    PROPERTIES PASS_REGULAR_EXPRESSION "CHARUCO-OK.*CHARUCO-STEREO-OK")
  set_tests_properties("apps: calibrate camera on the Franka images, and a board size they do not hold refused"
    PROPERTIES PASS_REGULAR_EXPRESSION "CAMERA-OK" SKIP_RETURN_CODE 77)
  # vgrip track on ViSP's real cube sequence and AprilTag photo, and malformed inputs refused (exit 2, nothing written).
  add_test(NAME "apps: track follows ViSP's real cube through all 218 frames and reads its AprilTag photo, and refuses malformed inputs"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/track_cli.sh $<TARGET_FILE:vgrip> ${CMAKE_CURRENT_BINARY_DIR}/track-cli)
  set_tests_properties("apps: track follows ViSP's real cube through all 218 frames and reads its AprilTag photo, and refuses malformed inputs"
    PROPERTIES PASS_REGULAR_EXPRESSION "PASS" SKIP_RETURN_CODE 77)
  # vgrip camera on two live GStreamer cameras (videotestsrc at 30 Hz, free-running: up to half a period apart).
  add_test(NAME "apps: camera pairs two live GStreamer cameras and stops at their end"
    COMMAND sh -c "P='videotestsrc is-live=true num-buffers=30 pattern=ball ! video/x-raw,format=GRAY8,width=320,height=240,framerate=30/1 ! appsink'; $<TARGET_FILE:vgrip> camera --source1 \"$P\" --source2 \"$P\" --eye-to-hand --max-skew-ms 20 --lcm-url memq:// --insecure --exit-at-end 2>&1")
  set_tests_properties("apps: camera pairs two live GStreamer cameras and stops at their end" PROPERTIES
    PASS_REGULAR_EXPRESSION "ended after 30 frames.*camera: stopped. (2[5-9]|30) stereo pairs published" TIMEOUT 60)
  # A camera that is not there: the reason, exit 2 (the V4L2 path, as far as a machine without a camera reaches).
  add_test(NAME "apps: camera refuses a V4L2 device that is not there"
    COMMAND sh -c "$<TARGET_FILE:vgrip> camera --source1 /dev/video99 --source2 /dev/video98 --eye-to-hand --lcm-url memq:// --insecure; echo exit=$?")
  set_tests_properties("apps: camera refuses a V4L2 device that is not there" PROPERTIES
    PASS_REGULAR_EXPRESSION "camera /dev/video99: V4L2 cannot open it.*exit=2" TIMEOUT 30)
  # vgrip track on a rendered stereo sequence with ground truth: stereo, KLT, mono, re-starts from the tags, bad rigs and pairs.
  add_test(NAME "apps: track on a rendered stereo sequence meets its error bounds against the truth and re-starts from the part's tags"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/track_truth.sh $<TARGET_FILE:vgrip> $<TARGET_FILE:render_sequence> ${CMAKE_CURRENT_BINARY_DIR}/track-truth)
  set_tests_properties("apps: track on a rendered stereo sequence meets its error bounds against the truth and re-starts from the part's tags"
    PROPERTIES PASS_REGULAR_EXPRESSION "PASS" TIMEOUT 300)
  # calibrate stereo with the Franka images as both cameras: the pair is the identity; lists of two lengths refused.
  add_test(NAME "apps: calibrate stereo writes both cameras and X_C1C2, and refuses image lists that do not pair"
    COMMAND ${CMAKE_COMMAND} -E chdir ${CMAKE_CURRENT_BINARY_DIR} sh -c
      "test -d ${franka_images} || { echo 'SKIPPED: no images at ${franka_images}'; exit 77; }; rm -rf stereo-cli && $<TARGET_FILE:vgrip> calibrate stereo --images1 ${franka_images} --images2 '${franka_images}/*.png' --cols 9 --rows 6 --square 0.0236 --fix-k3 --out stereo-cli > stereo-cli.txt && grep -q 'X 0, Y 0, Z 0, A 0, B 0, C 0' stereo-cli.txt && grep -q X_C1C2 stereo-cli/stereo.yaml && grep -q camera_matrix stereo-cli/camera2.yaml && grep -q 'pairs.: 8' stereo-cli/report.json && { $<TARGET_FILE:vgrip> calibrate stereo --images1 ${franka_images} --images2 '${franka_images}/*[1-7].png' --cols 9 --rows 6 --square 0.0236 --out stereo-bad 2> stereo-bad.txt; test $? -eq 2; } && grep -q 'names 8 images' stereo-bad.txt && test ! -e stereo-bad && echo STEREO-OK")
  set_tests_properties("apps: calibrate stereo writes both cameras and X_C1C2, and refuses image lists that do not pair"
    PROPERTIES PASS_REGULAR_EXPRESSION "STEREO-OK" SKIP_RETURN_CODE 77)
  # plan: the stations for the synthetic rig's cameras and frames, and what it says when the board's frame is missing.
  add_test(NAME "apps: calibrate plan"
    COMMAND sh -c "$<TARGET_FILE:vgrip> calibrate synth --out plan-cli --planned > /dev/null && $<TARGET_FILE:vgrip> calibrate plan --camera1 plan-cli/camera1.yaml --camera2 plan-cli/camera2.yaml --hand-eye plan-cli/ground_truth.yaml --out plan-cli/plan.yaml > plan-cli/out.txt && grep -q 'station 15' plan-cli/out.txt && grep -q 'excite all three' plan-cli/out.txt && test $(grep -c 'kuka:' plan-cli/plan.yaml) -eq 15 && grep -q 'c2_015.png' plan-cli/plan.yaml && grep -v X_RT plan-cli/ground_truth.yaml > plan-cli/frames.yaml && ! $<TARGET_FILE:vgrip> calibrate plan --camera1 plan-cli/camera1.yaml --hand-eye plan-cli/frames.yaml --out plan-cli/x.yaml 2> plan-cli/err.txt && grep -q 'no X_RT' plan-cli/err.txt && $<TARGET_FILE:vgrip> calibrate plan --camera1 plan-cli/camera1.yaml --tool1 '{X 58, Y -112, Z 64, A 92.9, B 2.3, C -1.7}' --board '{X 1200, Y -50, Z 20, A 17.2, B 0, C 0}' --stations 6 --out plan-cli/one.yaml > /dev/null && test $(grep -c 'kuka:' plan-cli/one.yaml) -eq 6 && $<TARGET_FILE:vgrip> calibrate plan --camera1 plan-cli/camera1.yaml --camera2 plan-cli/camera2.yaml --hand-eye plan-cli/ground_truth.yaml --intrinsics --intrinsics-views 12 --out plan-cli/pi.yaml > plan-cli/pi.txt && test $(grep -c 'kuka:' plan-cli/pi-intrinsics-c1.yaml) -eq 12 && grep -q 'intr_c2_012.png' plan-cli/pi-intrinsics-c2.yaml && grep -q 'calibrate camera --images' plan-cli/pi.txt && echo PLAN-OK")
  set_tests_properties("apps: calibrate plan" PROPERTIES PASS_REGULAR_EXPRESSION "PLAN-OK")
  add_test(NAME "apps: calibrate hand-eye refuses a missing dataset"
    COMMAND vgrip calibrate hand-eye does-not-exist.yaml --out x.yaml)
  set_tests_properties("apps: calibrate hand-eye refuses a missing dataset" PROPERTIES WILL_FAIL TRUE)
  add_test(NAME "apps: sim runs a scenario over memq and reports progress"
    COMMAND sh -c "printf 'belt_speed: 0.3\\nparts: 2\\nseed: 4\\n' > sim-scenario.yaml && $<TARGET_FILE:vgrip> sim --config sim-scenario.yaml --lcm-url memq:// --duration 1.5 --fast --insecure")
  set_tests_properties("apps: sim runs a scenario over memq and reports progress" PROPERTIES
    PASS_REGULAR_EXPRESSION "sim: t =   1.0 s" TIMEOUT 120)
  add_test(NAME "apps: sim runs the belt on a profile and writes the ground truth"
    COMMAND sh -c "$<TARGET_FILE:vgrip> sim --lcm-url memq:// --duration 2 --fast --insecure --parts 1 --belt-speed 0.1 --belt-profile '0.5:0.1 1:0.4' --truth-out sim-truth.csv --truth-every 2 && python3 ${CMAKE_CURRENT_SOURCE_DIR}/sim/check_truth.py sim-truth.csv 0.4 500")
  set_tests_properties("apps: sim runs the belt on a profile and writes the ground truth" PROPERTIES
    PASS_REGULAR_EXPRESSION "PASS" TIMEOUT 120)
  add_test(NAME "apps: sim puts the rig of a calib.yaml on the flange, and refuses one without X_FC2 or not a mapping"
    COMMAND sh -c "$<TARGET_FILE:vgrip> calibrate synth --out sim-rig --baseline 0.33 > /dev/null && $<TARGET_FILE:vgrip> calibrate hand-eye sim-rig/dataset.yaml --out sim-rig/calib.yaml --refine none > /dev/null 2>&1 && $<TARGET_FILE:vgrip> sim --lcm-url memq:// --duration 0.5 --fast --insecure --hand-eye sim-rig/calib.yaml > /dev/null 2>&1 && grep -v X_FC2 sim-rig/calib.yaml > sim-rig/half.yaml && $<TARGET_FILE:vgrip> sim --lcm-url memq:// --duration 0.5 --fast --insecure --hand-eye sim-rig/half.yaml 2>&1 | grep -q 'no X_FC2' && echo 5 > sim-rig/scalar.yaml && $<TARGET_FILE:vgrip> sim --lcm-url memq:// --duration 0.5 --fast --insecure --hand-eye sim-rig/scalar.yaml 2>&1 | grep -q 'a YAML mapping with X_FC1 expected' && echo RIG-OK")
  set_tests_properties("apps: sim puts the rig of a calib.yaml on the flange, and refuses one without X_FC2 or not a mapping" PROPERTIES
    PASS_REGULAR_EXPRESSION "RIG-OK" TIMEOUT 120)
  add_test(NAME "apps: sim refuses a belt profile whose times do not increase"
    COMMAND vgrip sim --lcm-url memq:// --duration 1 --fast --insecure --belt-profile "1:0.2 0.5:0.3")
  set_tests_properties("apps: sim refuses a belt profile whose times do not increase" PROPERTIES
    PASS_REGULAR_EXPRESSION "times must increase")
  add_test(NAME "apps: demo conveyor grips a part and writes report, pictures, video and truth"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo/demo_cli.sh $<TARGET_FILE:vgrip> ${CMAKE_CURRENT_BINARY_DIR}/demo-cli)
  set_tests_properties("apps: demo conveyor grips a part and writes report, pictures, video and truth" PROPERTIES
    TIMEOUT 300 PASS_REGULAR_EXPRESSION "PASS")
  add_test(NAME "demo: faults injected - loss, spikes, duplicates, reordering, a status outage, node restarts - hold the arm safe"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo/fault_scenarios.sh $<TARGET_FILE:vgrip> ${CMAKE_CURRENT_BINARY_DIR}/fault-scenarios)
  set_tests_properties("demo: faults injected - loss, spikes, duplicates, reordering, a status outage, node restarts - hold the arm safe"
    PROPERTIES TIMEOUT 600 PASS_REGULAR_EXPRESSION "PASS")
  add_test(NAME "apps: demo conveyor refuses --node sim without --lcm-url"
    COMMAND vgrip demo conveyor --node sim --out demo-x --insecure)
  set_tests_properties("apps: demo conveyor refuses --node sim without --lcm-url" PROPERTIES PASS_REGULAR_EXPRESSION "give --lcm-url")
  add_test(NAME "apps: --config: the command line wins over the file"
    COMMAND sh -c "printf 'duration: 300\nlcm_url: memq://\n' > cli-config.yaml && $<TARGET_FILE:vgrip> sim --config cli-config.yaml --duration 1.2 --insecure")
  set_tests_properties("apps: --config: the command line wins over the file" PROPERTIES
    PASS_REGULAR_EXPRESSION "sim: t =   1.0 s" TIMEOUT 30)
  add_test(NAME "apps: --config refuses a key that is not an option"
    COMMAND sh -c "printf 'belt_sped: 0.3\n' > typo-config.yaml && $<TARGET_FILE:vgrip> sim --config typo-config.yaml --lcm-url memq:// --duration 1 --insecure")
  set_tests_properties("apps: --config refuses a key that is not an option" PROPERTIES
    PASS_REGULAR_EXPRESSION "'belt_sped' is not an option of vgrip sim")
  add_test(NAME "apps: --config refuses a key that is a mapping with a message, not an abort (a fuzzer find)"
    COMMAND sh -c "printf '{}: 1\\n' > map-key-config.yaml; $<TARGET_FILE:vgrip> sim --config map-key-config.yaml --lcm-url memq:// --duration 1 --insecure; echo exit $?")
  set_tests_properties("apps: --config refuses a key that is a mapping with a message, not an abort (a fuzzer find)" PROPERTIES
    PASS_REGULAR_EXPRESSION "option names must be plain words" FAIL_REGULAR_EXPRESSION "terminate called|exit 134|exit 0")
  add_test(NAME "apps: tracker refuses --replay-out without a log to replay"
    COMMAND vgrip tracker --lcm-url memq:// --replay-out x.lcmlog --insecure)
  set_tests_properties("apps: tracker refuses --replay-out without a log to replay" PROPERTIES WILL_FAIL TRUE)
  add_test(NAME "apps: planner run refuses a place position of five joints"
    COMMAND vgrip planner run --taught does-not-matter.yaml --place-deg "0 0 0 0 0" --lcm-url memq://)
  set_tests_properties("apps: planner run refuses a place position of five joints" PROPERTIES
    PASS_REGULAR_EXPRESSION "6 joint angles")
  add_test(NAME "apps: planner run refuses a rest plane normal of zero length"
    COMMAND vgrip planner run --taught does-not-matter.yaml --rest-normal "0 0 0" --lcm-url memq://)
  set_tests_properties("apps: planner run refuses a rest plane normal of zero length" PROPERTIES
    PASS_REGULAR_EXPRESSION "--rest-normal: 3 finite numbers, not all zero")
  add_test(NAME "apps: sim refuses a bad scenario"
    COMMAND sh -c "printf 'belt_speed: fast\\n' > bad-scenario.yaml && $<TARGET_FILE:vgrip> sim --config bad-scenario.yaml --lcm-url memq:// --duration 1 --insecure")
  set_tests_properties("apps: sim refuses a bad scenario" PROPERTIES PASS_REGULAR_EXPRESSION "belt.speed" FAIL_REGULAR_EXPRESSION "sim: t =")
  add_test(NAME "apps: sim refuses to run without --key-file or --insecure"
    COMMAND vgrip sim --lcm-url memq:// --duration 1)
  set_tests_properties("apps: sim refuses to run without --key-file or --insecure" PROPERTIES
    PASS_REGULAR_EXPRESSION "give --key-file FILE" FAIL_REGULAR_EXPRESSION "sim: t =")
  add_test(NAME "apps: sim refuses a key file others may read"
    COMMAND sh -c "head -c 32 /dev/urandom > open-key && chmod 644 open-key && $<TARGET_FILE:vgrip> sim --key-file open-key --lcm-url memq:// --duration 1")
  set_tests_properties("apps: sim refuses a key file others may read" PROPERTIES
    PASS_REGULAR_EXPRESSION "mode 0644" FAIL_REGULAR_EXPRESSION "sim: t =")
  add_test(NAME "apps: keygen writes a 0600 key that the simulator takes"
    COMMAND sh -c "rm -f cell-key && $<TARGET_FILE:vgrip> keygen cell-key && test \"$(stat -c %a cell-key)\" = 600 && test \"$(stat -c %s cell-key)\" = 32 && ! $<TARGET_FILE:vgrip> keygen cell-key && $<TARGET_FILE:vgrip> sim --key-file cell-key --lcm-url memq:// --duration 1.2 --fast")
  set_tests_properties("apps: keygen writes a 0600 key that the simulator takes" PROPERTIES
    PASS_REGULAR_EXPRESSION "sim: t =   1.0 s" FAIL_REGULAR_EXPRESSION "WARNING")
  add_test(NAME "apps: sim holds parts tilted in a pallet"
    COMMAND vgrip sim --placement pallet --parts 5 --deviation-deg 5 --station "1.3 -0.3 0.6" --lcm-url memq:// --duration 1.2 --fast --insecure)
  set_tests_properties("apps: sim holds parts tilted in a pallet" PROPERTIES PASS_REGULAR_EXPRESSION "sim: t =   1.0 s")
  add_test(NAME "apps: sim --insecure warns"
    COMMAND vgrip sim --lcm-url memq:// --duration 1.2 --fast --insecure)
  set_tests_properties("apps: sim --insecure warns" PROPERTIES PASS_REGULAR_EXPRESSION "WARNING: running --insecure")
  # --images without --feature-size takes the 0.06 m triangle (at 0.12 m no vantage point holds the tags).
  add_test(NAME "apps: verify --images calibrates from rendered chessboards and measures from rendered tags"
    COMMAND sh -c "rm -rf verify-img && $<TARGET_FILE:vgrip> verify --images --baselines 0.33 --object-positions 1 --vantage-points 3 --ga-generations 20 --out verify-img > verify-img.txt 2>&1; grep -q 'rendered chessboard images' verify-img/report.json && grep -q 'calibration corners detected in' verify-img.txt && test -s verify-img/fig11.png && echo VERIFY-IMAGES-OK")
  set_tests_properties("apps: verify --images calibrates from rendered chessboards and measures from rendered tags" PROPERTIES
    PASS_REGULAR_EXPRESSION "VERIFY-IMAGES-OK" TIMEOUT 300)
  add_test(NAME "apps: verify writes the report, Fig. 11 and 12 and the summary"
    COMMAND sh -c "rm -rf verify-cli && $<TARGET_FILE:vgrip> verify --baselines 0.22,0.45 --object-positions 2 --vantage-points 4 --ga-generations 50 --out verify-cli; rc=$?; { { test $rc -eq 0 && ! grep -q MISSED verify-cli/summary.txt; } || { test $rc -eq 3 && grep -q MISSED verify-cli/summary.txt; }; } && test $(grep -c 'RP within 10 % of the true' verify-cli/summary.txt) -eq 2 && ! grep -q 'RP <=' verify-cli/summary.txt && test -s verify-cli/fig11.png && test -s verify-cli/fig12.png && grep -q iso9283 verify-cli/report.json && grep -q 'true calibration' verify-cli/summary.txt && echo VERIFY-OK")
  set_tests_properties("apps: verify writes the report, Fig. 11 and 12 and the summary" PROPERTIES
    PASS_REGULAR_EXPRESSION "VERIFY-OK" TIMEOUT 120)
  add_test(NAME "apps: bench calib" COMMAND vgrip bench calib --trials 2 --ga-trials 1 --checked-trials 0 --min-time 0.001)
  set_tests_properties("apps: bench calib" PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "opencv, moved corners.*planned ChArUco 24x18.*lsq robot-noise")
  add_test(NAME "apps: bench conveyor with and without the encoder, the belt stepped at each grip"
    COMMAND vgrip bench conveyor --speeds 0.5 --methods 15a --predictor on --encoder on,off --belt-step-at-grip 1.3 --parts 1 --seed 41)
  set_tests_properties("apps: bench conveyor with and without the encoder, the belt stepped at each grip" PROPERTIES TIMEOUT 300
    PASS_REGULAR_EXPRESSION "0.50   15a    on    on    on     1.30     100%.*0.50   15a    on    off   on     1.30       0%")
  add_test(NAME "apps: bench math --json"
    COMMAND ${CMAKE_COMMAND} -DVGRIP=$<TARGET_FILE:vgrip> -P ${CMAKE_CURRENT_SOURCE_DIR}/apps/bench_json_check.cmake)
  set_tests_properties("apps: bench math --json" PROPERTIES TIMEOUT 300)
  # Every phase answered (a datagram count and a p50 in each row), the loaded ones with one spinner.
  add_test(NAME "apps: bench lcm streams signed stereo pairs at 60 Hz between two processes over UDP multicast in a private namespace"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/bench_lcm_stream.sh $<TARGET_FILE:vgrip>)
  set_tests_properties("apps: bench lcm streams signed stereo pairs at 60 Hz between two processes over UDP multicast in a private namespace"
    PROPERTIES TIMEOUT 60 PASS_REGULAR_EXPRESSION "PASS" RUN_SERIAL TRUE)
  add_test(NAME "apps: bench rsi runs its four phases and the driver's per-mode times"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/bench_rsi_check.sh $<TARGET_FILE:vgrip>)
  set_tests_properties("apps: bench rsi runs its four phases and the driver's per-mode times" PROPERTIES TIMEOUT 60 RUN_SERIAL TRUE
    PASS_REGULAR_EXPRESSION "PASS")
endif()

# find_package(vgrip) from a separate project: install this build to a scratch prefix, then
# configure, build and run tests/package/consumer against it.
add_test(NAME "package: install and find_package(vgrip)"
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SRC=${CMAKE_CURRENT_SOURCE_DIR}/package/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/package-check
    -DGENERATOR=${CMAKE_GENERATOR}
    -DCXX_FLAGS=${CMAKE_CXX_FLAGS}
    -DLINK_FLAGS=${CMAKE_EXE_LINKER_FLAGS}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/package/check_package.cmake)
set_tests_properties("package: install and find_package(vgrip)" PROPERTIES TIMEOUT 600)

# Scenario tests of the whole cell (simulator, tracker, planner in lockstep): the slow ones, few and bounded.
vgrip_add_test(demo ONLY_SCENARIOS SOURCES demo/conveyor_test.cpp DEPS vgrip::demo ${VISP_LIBRARIES} SCENARIO_TIMEOUT 400)
if(CMAKE_CXX_FLAGS MATCHES "sanitize")
  target_compile_definitions(test_demo PRIVATE VGRIP_SANITIZED)
endif()
if(VGRIP_BUILD_APPS)
  add_executable(log_diff msgs/log_diff.cpp)
  target_link_libraries(log_diff PRIVATE vgrip::msgs)
  add_test(NAME "demo: a recorded run replayed through vgrip tracker and vgrip planner run gives the same outputs"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo/record_replay.sh $<TARGET_FILE:vgrip> $<TARGET_FILE:log_diff>)
  set_tests_properties("demo: a recorded run replayed through vgrip tracker and vgrip planner run gives the same outputs"
    PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "PASS")
  # Lockstep needs no pace, so this one runs under the sanitizers too.
  add_test(NAME "demo: three processes in lockstep over UDP multicast repeat the one-process run exactly"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo/lockstep_multiprocess.sh $<TARGET_FILE:vgrip> $<TARGET_FILE:log_diff>)
  set_tests_properties("demo: three processes in lockstep over UDP multicast repeat the one-process run exactly"
    PROPERTIES TIMEOUT 400 PASS_REGULAR_EXPRESSION "PASS" RUN_SERIAL TRUE)
endif()
# Real time across processes: under the sanitizers the simulator cannot keep pace with the clock, so
# this one runs in the release build only (the lockstep scenario tests above run under both).
if(VGRIP_BUILD_APPS AND NOT CMAKE_CXX_FLAGS MATCHES "sanitize")
  add_test(NAME "demo: simulator, tracker and planner as three processes over UDP multicast grip a part"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo/multiprocess_demo.sh $<TARGET_FILE:vgrip>)
  set_tests_properties("demo: simulator, tracker and planner as three processes over UDP multicast grip a part"
    PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "PASS" RUN_SERIAL TRUE)
  add_test(NAME "demo: tracker and planner processes answer real traffic within 0.5 s after a forged far-future message and a hostile burst on each input"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo/forged_inputs.sh $<TARGET_FILE:vgrip> $<TARGET_FILE:bus_player>)
  set_tests_properties("demo: tracker and planner processes answer real traffic within 0.5 s after a forged far-future message and a hostile burst on each input"
    PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "PASS" RUN_SERIAL TRUE)
  add_test(NAME "demo: the three processes change the cell key while they grip three parts, and refuse nothing for it"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo/multiprocess_demo.sh $<TARGET_FILE:vgrip> keychange)
  set_tests_properties("demo: the three processes change the cell key while they grip three parts, and refuse nothing for it"
    PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "PASS" RUN_SERIAL TRUE)
  add_test(NAME "nodes: vgrip camera plays a recorded run's stereo pairs into vgrip tracker with the run's arm as processes over UDP multicast, and says when a source ends or fails"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/nodes/camera_cell.sh $<TARGET_FILE:vgrip> $<TARGET_FILE:log_frames> $<TARGET_FILE:camera_peer>)
  set_tests_properties("nodes: vgrip camera plays a recorded run's stereo pairs into vgrip tracker with the run's arm as processes over UDP multicast, and says when a source ends or fails"
    PROPERTIES TIMEOUT 120 PASS_REGULAR_EXPRESSION "PASS" RUN_SERIAL TRUE)
  add_test(NAME "view: a recorded demo in headless chromium: the screenshot where the arm holds a part, 30 frames per second, the page reconnects to a restarted server, and a live demo served"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/view/view_browser.sh $<TARGET_FILE:vgrip> $<TARGET_FILE:view_probe>)
  set_tests_properties("view: a recorded demo in headless chromium: the screenshot where the arm holds a part, 30 frames per second, the page reconnects to a restarted server, and a live demo served"
    PROPERTIES TIMEOUT 180 PASS_REGULAR_EXPRESSION "PASS" SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
  add_test(NAME "demo: the three processes through vgrip relay losing 20 % of the commands grip a part printed with Standard41h12 tags"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo/multiprocess_demo.sh $<TARGET_FILE:vgrip> relay)
  set_tests_properties("demo: the three processes through vgrip relay losing 20 % of the commands grip a part printed with Standard41h12 tags"
    PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "PASS" RUN_SERIAL TRUE)
endif()

# Labels of the tests added above by add_test (the Catch2 ones are labelled by vgrip_add_test): `package`
# installs and builds a consumer, `multiprocess` spawns several processes or a network namespace, `scenario`
# runs the simulated cell, the chapter's experiment, a benchmark or a calibration through the command, and
# `unit` is the rest (one quick process each). Run one label with `ctest -L unit` (scripts/test.sh unit).
get_property(vgrip_script_tests DIRECTORY PROPERTY TESTS)
foreach(t ${vgrip_script_tests})
  if(t MATCHES "^package:")
    set(label package)
  elseif(t MATCHES "processes|namespace|replayed through")
    set(label multiprocess)
  elseif(t MATCHES "^demo:|^view: a recorded demo|^apps: (sim (runs|puts|holds|--insecure)|demo conveyor grips|verify|bench|calibrate (synth|plan|camera and stereo on rendered)|keygen|--config: the command line|track on a rendered)")
    set(label scenario)
  else()
    set(label unit)
  endif()
  set_tests_properties("${t}" PROPERTIES LABELS ${label})
endforeach()
if(VGRIP_BUILD_APPS AND NOT CMAKE_CXX_FLAGS MATCHES "sanitize")
  # Label realtime: a pass that depends on wall-clock time (the soak's 3-minute version, against the
  # clock; the 0.5 s recovery after forged input). Like the other multi-process cell tests they are not
  # built under the sanitizers, whose binaries run several times slower. scripts/soak.sh MINUTES runs the
  # soak for as long as asked; here the tracker and the planner are each killed every 45 s, 22 s apart.
  add_test(NAME "demo: soak: the cell as four processes over UDP multicast for 3 minutes, with relay faults, tracker and planner restarts"
    COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/soak.sh 3 --vgrip $<TARGET_FILE:vgrip> --out ${CMAKE_CURRENT_BINARY_DIR}/soak-output)
  set_tests_properties("demo: soak: the cell as four processes over UDP multicast for 3 minutes, with relay faults, tracker and planner restarts"
    PROPERTIES LABELS "multiprocess;realtime" TIMEOUT 420 PASS_REGULAR_EXPRESSION "PASS" RUN_SERIAL TRUE)
  set_tests_properties("demo: tracker and planner processes answer real traffic within 0.5 s after a forged far-future message and a hostile burst on each input"
    PROPERTIES LABELS "multiprocess;realtime")
  # The RSI node against its controller peer at 4 ms against the clock (answers in time for the next cycle).
  add_test(NAME "rsi: vgrip arm rsi and a KUKA controller's RSI end as two processes over UDP: IPOC echoed, a signed PTP executed, a restart from hold"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rsi/rsi_multiprocess.sh $<TARGET_FILE:vgrip> $<TARGET_FILE:rsi_peer>)
  set_tests_properties("rsi: vgrip arm rsi and a KUKA controller's RSI end as two processes over UDP: IPOC echoed, a signed PTP executed, a restart from hold"
    PROPERTIES LABELS "multiprocess;realtime" TIMEOUT 60 PASS_REGULAR_EXPRESSION "PASS" RUN_SERIAL TRUE)
  # The whole cell with the simulated arm as the KUKA controller and vgrip arm rsi between it and the planner.
  add_test(NAME "rsi: the cell through RSI - simulated controller, vgrip arm rsi, tracker, planner as processes - grips three parts at 0.25 m/s, as the bus path does"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo/rsi_cell.sh $<TARGET_FILE:vgrip> 0.25)
  set_tests_properties("rsi: the cell through RSI - simulated controller, vgrip arm rsi, tracker, planner as processes - grips three parts at 0.25 m/s, as the bus path does"
    PROPERTIES LABELS "multiprocess;realtime" TIMEOUT 300 PASS_REGULAR_EXPRESSION "PASS" RUN_SERIAL TRUE)
endif()
