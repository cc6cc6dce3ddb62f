# Tests of the Linux HAL backends. The vcan (MWD_TEST_CAN_IFACE) and gpio-sim
# (MWD_TEST_GPIOCHIP_LABEL) tests skip without their environment variable.
include(GoogleTest)

add_executable(mwd_linux_tests
  ad7689_model.cpp
  test_ad7689.cpp
  test_clock_realtime.cpp
  test_socketcan.cpp
  test_gpiod.cpp
  test_flow_input.cpp)
# firmware/linux: mwd-probe-linux's header-only pieces (flow_input.hpp)
target_include_directories(mwd_linux_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../firmware/linux)
target_link_libraries(mwd_linux_tests PRIVATE mwd_hal_linux mwd_firmware GTest::gtest_main mwd_warnings)
gtest_discover_tests(mwd_linux_tests PROPERTIES LABELS linux TIMEOUT 120 DISCOVERY_TIMEOUT 60)
