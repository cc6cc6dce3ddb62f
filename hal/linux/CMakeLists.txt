# Linux backends of the HAL (clock, real-time setup, spidev, libgpiod v1.6, SocketCAN) and the
# AD7689 driver (portable: SPI + clock interfaces only). Needs the targets mwd_hal and mwd_warnings
# from the top level (tests/linux/standalone provides them); links nothing of the firmware (ctest
# include_rules, scripts/check_includes.py).
find_package(PkgConfig REQUIRED)
pkg_check_modules(GPIOD REQUIRED IMPORTED_TARGET libgpiod)

add_library(mwd_hal_linux STATIC
  src/linux_clock.cpp
  src/realtime.cpp
  src/spidev.cpp
  src/ad7689.cpp
  src/gpiod.cpp
  src/socketcan.cpp)
target_include_directories(mwd_hal_linux PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mwd_hal_linux PUBLIC mwd_hal PkgConfig::GPIOD PRIVATE mwd_warnings)
