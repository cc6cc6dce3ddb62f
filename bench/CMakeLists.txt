find_package(benchmark REQUIRED)
# libfixmath (Debian libfixmath-dev: Q16.16, no CMake config): the reference the fixed-point
# benchmark compares our Q31.32 functions with.
find_path(LIBFIXMATH_INCLUDE_DIR libfixmath/fix16.h REQUIRED)
find_library(LIBFIXMATH_LIBRARY NAMES libfixmath liblibfixmath.a fixmath REQUIRED)
add_executable(mwd-bench mwd_bench.cpp dynamic.cpp directional.cpp fixed_bench.cpp)
target_include_directories(mwd-bench SYSTEM PRIVATE ${LIBFIXMATH_INCLUDE_DIR})
target_link_libraries(mwd-bench PRIVATE mwd_hostsim benchmark::benchmark nlohmann_json::nlohmann_json mwd_warnings
  ${LIBFIXMATH_LIBRARY})
