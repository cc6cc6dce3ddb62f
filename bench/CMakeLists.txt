find_package(benchmark REQUIRED)
add_executable(mwd-bench mwd_bench.cpp dynamic.cpp)
target_link_libraries(mwd-bench PRIVATE mwd_hostsim benchmark::benchmark nlohmann_json::nlohmann_json mwd_warnings)
