add_library(mwd_hostsim STATIC src/sample_log.cpp src/replay.cpp)
target_include_directories(mwd_hostsim PUBLIC include)
target_link_libraries(mwd_hostsim PUBLIC mwd_firmware PRIVATE mwd_warnings)

add_executable(mwd-sim src/main.cpp)
target_link_libraries(mwd-sim PRIVATE mwd_hostsim CLI11::CLI11 mwd_warnings)
