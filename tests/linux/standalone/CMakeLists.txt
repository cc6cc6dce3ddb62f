# Standalone build of hal/linux and tests/linux, for working on them without the whole tree:
#   cmake -S tests/linux/standalone -B build/linux-helper && cmake --build build/linux-helper
#   ctest --test-dir build/linux-helper   (or build/linux-helper/tests/mwd_linux_tests)
# Defines the few top-level targets they need, as the root CMakeLists.txt does.
cmake_minimum_required(VERSION 3.25)
project(mwd_hal_linux_standalone LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

get_filename_component(MWD_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../../.. ABSOLUTE)

add_library(mwd_warnings INTERFACE)
target_compile_options(mwd_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wconversion -Wsign-conversion -Wdouble-promotion -Wshadow -Werror)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
add_library(mwd_algo INTERFACE)
target_include_directories(mwd_algo INTERFACE ${MWD_ROOT}/algo/include)
target_link_libraries(mwd_algo INTERFACE Eigen3::Eigen)
target_compile_definitions(mwd_algo INTERFACE EIGEN_NO_MALLOC EIGEN_MPL2_ONLY)
add_library(mwd_hal INTERFACE)
target_include_directories(mwd_hal INTERFACE ${MWD_ROOT}/hal/include)
add_library(mwd_firmware INTERFACE)
target_include_directories(mwd_firmware INTERFACE ${MWD_ROOT}/firmware/include)
target_link_libraries(mwd_firmware INTERFACE mwd_algo mwd_hal)

enable_testing()
find_package(GTest REQUIRED)
add_subdirectory(${MWD_ROOT}/hal/linux ${CMAKE_BINARY_DIR}/hal_linux)
add_subdirectory(${MWD_ROOT}/tests/linux ${CMAKE_BINARY_DIR}/tests)
