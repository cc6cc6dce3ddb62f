include(GoogleTest)

add_executable(mwd_unit_tests unit/test_static_solution.cpp unit/test_sample_log.cpp unit/test_calibration.cpp
  unit/test_sampler.cpp unit/test_dynamic.cpp unit/test_conversion_track.cpp)
target_link_libraries(mwd_unit_tests PRIVATE mwd_hostsim GTest::gtest_main mwd_warnings)
target_compile_definitions(mwd_unit_tests PRIVATE MWD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(mwd_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

add_executable(mwd_system_tests system/test_replay.cpp)
target_link_libraries(mwd_system_tests PRIVATE mwd_hostsim GTest::gtest_main mwd_warnings)
target_compile_definitions(mwd_system_tests PRIVATE
  MWD_SIM_EXE="$<TARGET_FILE:mwd-sim>" MWD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(mwd_system_tests mwd-sim)
gtest_discover_tests(mwd_system_tests PROPERTIES LABELS system DISCOVERY_TIMEOUT 60)

add_executable(mwd_run_tests system/test_run.cpp)
target_link_libraries(mwd_run_tests PRIVATE mwd_hostsim nlohmann_json::nlohmann_json GTest::gtest_main mwd_warnings)
target_compile_definitions(mwd_run_tests PRIVATE
  MWD_SIM_EXE="$<TARGET_FILE:mwd-sim>" MWD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(mwd_run_tests mwd-sim)
gtest_discover_tests(mwd_run_tests PROPERTIES LABELS system DISCOVERY_TIMEOUT 60)

# CAN protocol (S5): the firmware's packers, queue, schedule and command handler; the surface decoder.
add_executable(mwd_can_tests unit/test_can.cpp)
target_link_libraries(mwd_can_tests PRIVATE mwd_surface GTest::gtest_main mwd_warnings)
target_compile_definitions(mwd_can_tests PRIVATE MWD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(mwd_can_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

add_executable(mwd_decode_tests system/test_decode.cpp)
target_link_libraries(mwd_decode_tests PRIVATE mwd_surface nlohmann_json::nlohmann_json GTest::gtest_main mwd_warnings)
target_compile_definitions(mwd_decode_tests PRIVATE MWD_SIM_EXE="$<TARGET_FILE:mwd-sim>"
  MWD_DECODE_EXE="$<TARGET_FILE:mwd-decode>" MWD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(mwd_decode_tests mwd-sim mwd-decode)
gtest_discover_tests(mwd_decode_tests PROPERTIES LABELS system DISCOVERY_TIMEOUT 60)

# Fuzzers (libFuzzer needs clang; the main build uses g++): a script builds them with clang++ into
# the build tree and runs each for MWD_FUZZ_SECONDS (default 20) on its corpus in tests/fuzz/corpus.
find_program(MWD_CLANGXX NAMES clang++-14 clang++)
if(MWD_CLANGXX)
  option(MWD_FUZZ "Build and run the libFuzzer targets in ctest (label fuzz)" ON)
else()
  option(MWD_FUZZ "Build and run the libFuzzer targets in ctest (label fuzz)" OFF)
endif()
if(MWD_FUZZ)
  if(NOT MWD_CLANGXX)
    message(FATAL_ERROR "MWD_FUZZ=ON needs clang++ (apt-get install clang-14 libclang-rt-14-dev)")
  endif()
  foreach(target candump frame_decode command)
    add_test(NAME fuzz_${target}
      COMMAND bash ${CMAKE_SOURCE_DIR}/tests/fuzz/run_fuzz.sh ${MWD_CLANGXX} ${CMAKE_BINARY_DIR}/fuzz ${target})
    set_tests_properties(fuzz_${target} PROPERTIES LABELS fuzz TIMEOUT 600)
  endforeach()
endif()
