# mwd-probe-linux: the probe on a Linux board (boards/linux-sbc, boards/linux-host).
find_package(Threads REQUIRED)
add_executable(mwd-probe-linux main.cpp)
target_include_directories(mwd-probe-linux PRIVATE ${MWD_BOARD_INCLUDE})
target_link_libraries(mwd-probe-linux PRIVATE mwd_hal_linux mwd_firmware Threads::Threads mwd_warnings)
install(TARGETS mwd-probe-linux RUNTIME DESTINATION bin)
