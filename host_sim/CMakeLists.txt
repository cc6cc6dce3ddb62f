add_library(mwd_hostsim STATIC src/sample_log.cpp src/replay.cpp src/calib_json.cpp src/scenario.cpp
  src/probe_model.cpp src/run.cpp src/cli.cpp src/sweep.cpp src/can_log.cpp)
target_include_directories(mwd_hostsim PUBLIC include ${MWD_BOARD_INCLUDE})
find_package(Threads REQUIRED)
target_link_libraries(mwd_hostsim PUBLIC mwd_firmware mwd_hal_sim CLI11::CLI11 Threads::Threads PRIVATE mwd_warnings
  nlohmann_json::nlohmann_json)

add_executable(mwd-sim src/main.cpp)
target_link_libraries(mwd-sim PRIVATE mwd_hostsim CLI11::CLI11 mwd_warnings)
