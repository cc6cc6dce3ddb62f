add_library(mwd_hostsim STATIC src/sample_log.cpp src/replay.cpp src/calib_json.cpp src/scenario.cpp
  src/probe_model.cpp src/run.cpp src/cli.cpp src/sweep.cpp src/can_log.cpp src/calib_cli.cpp
  src/directional_out.cpp src/out_file.cpp)
target_include_directories(mwd_hostsim PUBLIC include ${MWD_BOARD_INCLUDE})
find_package(Threads REQUIRED)
target_link_libraries(mwd_hostsim PUBLIC mwd_firmware mwd_hal_sim CLI11::CLI11 Threads::Threads PRIVATE mwd_warnings
  nlohmann_json::nlohmann_json)

add_executable(mwd-sim src/main.cpp)
target_link_libraries(mwd-sim PRIVATE mwd_hostsim CLI11::CLI11 mwd_warnings)

# The MCU images' processing on the host (tests/mcu compares the images with it).
add_executable(mwd-probe-host src/probe_host.cpp src/out_file.cpp)
target_include_directories(mwd-probe-host PRIVATE include ${CMAKE_SOURCE_DIR}/firmware/app
  ${CMAKE_SOURCE_DIR}/boards/cortex-m4f/include ${CMAKE_SOURCE_DIR}/boards/cortex-m0/include
  ${CMAKE_SOURCE_DIR}/boards/common/include)
target_link_libraries(mwd-probe-host PRIVATE mwd_firmware CLI11::CLI11 mwd_warnings)
# Scalar Eigen, as on the MCU (no SIMD there): the same operation order, so the same float bits.
target_compile_definitions(mwd-probe-host PRIVATE EIGEN_DONT_VECTORIZE)

# The long soak of the whole firmware loop (README "Soak"; ctest runs a short one).
add_executable(mwd-soak src/soak.cpp)
target_link_libraries(mwd-soak PRIVATE mwd_hostsim CLI11::CLI11 mwd_warnings)
