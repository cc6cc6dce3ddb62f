cmake_minimum_required(VERSION 3.25)
project(mwd_probe VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(MWD_WERROR "Treat warnings in the project's own code as errors" OFF)
option(MWD_BUILD_TESTS "Build the unit and system tests" ON)
option(MWD_BUILD_HOST_TOOLS "Build mwd-sim, mwd-bench and the surface tools" ON)
option(MWD_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MWD_BUILD_BENCH "Build mwd-bench (with the host tools)" ON)
option(MWD_BUILD_GENERIC_TESTS "Build the unit/system/fuzz suite of tests/ (a Linux board may turn it off)" ON)
option(MWD_COVERAGE "Build with gcov line coverage (--coverage, -O0): preset coverage, scripts/coverage.sh" OFF)

# Every executable of a preset lands in build/<preset>/bin.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# Warnings for the project's own code (third-party headers are included as SYSTEM).
add_library(mwd_warnings INTERFACE)
target_compile_options(mwd_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wconversion -Wsign-conversion -Wdouble-promotion -Wshadow
  $<$<BOOL:${MWD_WERROR}>:-Werror>)

if(MWD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

if(MWD_COVERAGE)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    message(FATAL_ERROR "MWD_COVERAGE=ON: gcovr reads gcov data from g++ (compiler: ${CMAKE_CXX_COMPILER_ID})")
  endif()
  # -O0 so that every source line maps to code; -fprofile-update=atomic because the host tools
  # run threads (mwd-sim sweep) and the counters must not race.
  add_compile_options(--coverage -O0 -fprofile-update=atomic)
  add_link_options(--coverage)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

set(MWD_BOARD host CACHE STRING "Target board: a folder under boards/")
if(NOT EXISTS ${CMAKE_SOURCE_DIR}/boards/${MWD_BOARD}/board.cmake)
  message(FATAL_ERROR "MWD_BOARD=${MWD_BOARD}: no boards/${MWD_BOARD}/board.cmake")
endif()
include(boards/${MWD_BOARD}/board.cmake)

add_subdirectory(algo)
add_subdirectory(hal)
add_subdirectory(firmware)

if(MWD_MCU)
  # An MCU board: the firmware image and its QEMU tests only (no host tools, no GoogleTest).
  add_subdirectory(firmware/app)
  enable_testing()
  add_subdirectory(tests/mcu)
  return()
endif()

if(MWD_BUILD_HOST_TOOLS)
  find_package(CLI11 REQUIRED)
  find_package(nlohmann_json 3.10 REQUIRED)
  add_subdirectory(host_sim)
  add_subdirectory(surface)
  if(MWD_BUILD_BENCH)
    add_subdirectory(bench)
  endif()
endif()

if(MWD_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  if(MWD_BUILD_GENERIC_TESTS)
    add_subdirectory(tests)
  endif()
endif()

# A Linux board (boards/linux-sbc, boards/linux-host): the Linux HAL, mwd-probe-linux, the Linux
# HAL tests (label linux), the VM tests (label kernel, linux-host only), the .deb (deploy/).
if(MWD_HAL_BACKEND STREQUAL "linux")
  add_subdirectory(hal/linux)
  add_subdirectory(firmware/linux)
  if(MWD_BUILD_TESTS)
    add_subdirectory(tests/linux)
    if(MWD_KERNEL_TESTS)
      add_subdirectory(tests/kernel)
    endif()
  endif()
  add_subdirectory(deploy)
endif()
