find_package(benchmark REQUIRED)
add_executable(mwd-bench mwd_bench.cpp)
target_link_libraries(mwd-bench PRIVATE mwd_hostsim benchmark::benchmark mwd_warnings)
