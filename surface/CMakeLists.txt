# Surface side of the CAN protocol: the decoder library (shared with the fuzzers and tests),
# mwd-decode and its throughput benchmark.
add_library(mwd_surface STATIC src/candump.cpp src/decode.cpp src/output.cpp src/dbc.cpp src/survey.cpp)
target_include_directories(mwd_surface PUBLIC include)
target_link_libraries(mwd_surface PUBLIC mwd_firmware PRIVATE mwd_warnings)

add_executable(mwd-decode src/main.cpp)
target_link_libraries(mwd-decode PRIVATE mwd_surface CLI11::CLI11 mwd_warnings)

find_package(benchmark REQUIRED)
add_executable(mwd-decode-bench src/bench.cpp)
target_link_libraries(mwd-decode-bench PRIVATE mwd_surface benchmark::benchmark mwd_warnings)
