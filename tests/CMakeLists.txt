include(GoogleTest)

add_executable(mwd_unit_tests unit/test_static_solution.cpp unit/test_sample_log.cpp unit/test_calibration.cpp
  unit/test_sampler.cpp)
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
