include(GoogleTest)

add_executable(mwd_unit_tests unit/test_static_solution.cpp unit/test_sample_log.cpp unit/test_calibration.cpp
  unit/test_sampler.cpp unit/test_dynamic.cpp unit/test_conversion_track.cpp unit/test_fixed.cpp
  unit/test_float_math.cpp unit/test_directional.cpp unit/test_phase_smoother.cpp)
target_link_libraries(mwd_unit_tests PRIVATE mwd_hostsim GTest::gtest_main mwd_warnings)
target_compile_definitions(mwd_unit_tests PRIVATE MWD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(mwd_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

add_executable(mwd_system_tests system/test_replay.cpp)
target_link_libraries(mwd_system_tests PRIVATE mwd_hostsim GTest::gtest_main mwd_warnings)
target_compile_definitions(mwd_system_tests PRIVATE
  MWD_SIM_EXE="$<TARGET_FILE:mwd-sim>" MWD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(mwd_system_tests mwd-sim)
gtest_discover_tests(mwd_system_tests PROPERTIES LABELS system DISCOVERY_TIMEOUT 60)

add_executable(mwd_run_tests system/test_run.cpp)
target_link_libraries(mwd_run_tests PRIVATE mwd_hostsim nlohmann_json::nlohmann_json GTest::gtest_main mwd_warnings)
target_compile_definitions(mwd_run_tests PRIVATE
  MWD_SIM_EXE="$<TARGET_FILE:mwd-sim>" MWD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(mwd_run_tests mwd-sim)
gtest_discover_tests(mwd_run_tests PROPERTIES LABELS system DISCOVERY_TIMEOUT 60)

# The simulator's timeline (S9 part 5, docs/timeline.md): segments, vibration, shocks, flow.
add_executable(mwd_timeline_tests system/test_timeline.cpp)
target_link_libraries(mwd_timeline_tests PRIVATE mwd_hostsim nlohmann_json::nlohmann_json GTest::gtest_main mwd_warnings)
target_compile_definitions(mwd_timeline_tests PRIVATE
  MWD_SIM_EXE="$<TARGET_FILE:mwd-sim>" MWD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(mwd_timeline_tests mwd-sim)
gtest_discover_tests(mwd_timeline_tests PROPERTIES LABELS system DISCOVERY_TIMEOUT 60)

# mwd-sim calib: the lab calibration JSON into the flash blob and back, checks, refusals, usage errors.
add_executable(mwd_calib_tests system/test_calib.cpp)
target_link_libraries(mwd_calib_tests PRIVATE mwd_hostsim GTest::gtest_main mwd_warnings)
target_compile_definitions(mwd_calib_tests PRIVATE
  MWD_SIM_EXE="$<TARGET_FILE:mwd-sim>" MWD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(mwd_calib_tests mwd-sim)
gtest_discover_tests(mwd_calib_tests PROPERTIES LABELS system DISCOVERY_TIMEOUT 60)

# Fixed point (S4): the Q31.32 tests again with only the uint64 paths (as on 32-bit ARM, which has
# no __int128): the same results, bit for bit (OutputHash), as the fast paths.
add_executable(mwd_fixed_portable_tests unit/test_fixed.cpp)
target_link_libraries(mwd_fixed_portable_tests PRIVATE mwd_algo GTest::gtest_main mwd_warnings)
target_compile_definitions(mwd_fixed_portable_tests PRIVATE MWD_FIXED_PORTABLE_ONLY)
gtest_discover_tests(mwd_fixed_portable_tests TEST_PREFIX portable. PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# Fixed point (S4): the Q31.32 tests again with the armv6-m primitives (Cortex-M0: 32×32→64 products
# from 16-bit halves, division without a divide instruction; MWD_FIXED_FORCE_ARMV6M builds that code
# on the host), compared with the __int128 paths, which stay the reference here.
add_executable(mwd_fixed_armv6m_tests unit/test_fixed.cpp)
target_link_libraries(mwd_fixed_armv6m_tests PRIVATE mwd_algo GTest::gtest_main mwd_warnings)
target_compile_definitions(mwd_fixed_armv6m_tests PRIVATE MWD_FIXED_FORCE_ARMV6M)
gtest_discover_tests(mwd_fixed_armv6m_tests TEST_PREFIX armv6m. PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# Fixed point (S4): the same bits on 32-bit ARM (cross-compiled, run under qemu-user) as on the host;
# skipped when the cross compiler or qemu is missing.
add_test(NAME fixed_arm_bit_identical
  COMMAND bash ${CMAKE_SOURCE_DIR}/tests/cross/run_arm_hash.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/cross)
set_tests_properties(fixed_arm_bit_identical PROPERTIES LABELS unit SKIP_RETURN_CODE 77 TIMEOUT 300)

# Fixed point (S4): mwd-sim run/replay --scalar fixed against --scalar double.
add_executable(mwd_fixed_scalar_tests system/test_fixed_scalar.cpp)
target_link_libraries(mwd_fixed_scalar_tests PRIVATE mwd_hostsim GTest::gtest_main mwd_warnings)
target_compile_definitions(mwd_fixed_scalar_tests PRIVATE
  MWD_SIM_EXE="$<TARGET_FILE:mwd-sim>" MWD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(mwd_fixed_scalar_tests mwd-sim)
gtest_discover_tests(mwd_fixed_scalar_tests PROPERTIES LABELS system DISCOVERY_TIMEOUT 60)

# CAN protocol (S5): the firmware's packers, queue, schedule and command handler; the surface decoder.
add_executable(mwd_can_tests unit/test_can.cpp unit/test_can_edges.cpp unit/test_can_packing.cpp unit/test_text.cpp)
target_link_libraries(mwd_can_tests PRIVATE mwd_surface GTest::gtest_main mwd_warnings)
target_compile_definitions(mwd_can_tests PRIVATE MWD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(mwd_can_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# The decoder's survey and dynamics records (S9): assembled from packed frames, their output formats.
add_executable(mwd_survey_decode_tests unit/test_survey_decode.cpp)
target_link_libraries(mwd_survey_decode_tests PRIVATE mwd_surface GTest::gtest_main mwd_warnings)
gtest_discover_tests(mwd_survey_decode_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

add_executable(mwd_decode_tests system/test_decode.cpp)
target_link_libraries(mwd_decode_tests PRIVATE mwd_surface nlohmann_json::nlohmann_json GTest::gtest_main mwd_warnings)
target_compile_definitions(mwd_decode_tests PRIVATE MWD_SIM_EXE="$<TARGET_FILE:mwd-sim>"
  MWD_DECODE_EXE="$<TARGET_FILE:mwd-decode>" MWD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(mwd_decode_tests mwd-sim mwd-decode)
gtest_discover_tests(mwd_decode_tests PROPERTIES LABELS system DISCOVERY_TIMEOUT 60)

# The decoder against hostile input (S12): number formatting byte-identical to printf, the bus
# clock's outlier rule, error frames, the line reader's BOM and stop flag.
add_executable(mwd_decode_robust_tests unit/test_decode_robust.cpp)
target_link_libraries(mwd_decode_robust_tests PRIVATE mwd_surface GTest::gtest_main mwd_warnings)
gtest_discover_tests(mwd_decode_robust_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# mwd-decode as a careless user and a hostile input meet it (S12): signals while blocked, output
# files replaced only when the run is done, refused runs touching nothing, bounded memory,
# timestamp outliers, BOM, error frames, --wits-tcp without --format wits.
add_executable(mwd_decode_fault_tests system/test_decode_faults.cpp)
target_link_libraries(mwd_decode_fault_tests PRIVATE mwd_surface nlohmann_json::nlohmann_json GTest::gtest_main mwd_warnings)
target_compile_definitions(mwd_decode_fault_tests PRIVATE MWD_DECODE_EXE="$<TARGET_FILE:mwd-decode>")
add_dependencies(mwd_decode_fault_tests mwd-decode)
gtest_discover_tests(mwd_decode_fault_tests PROPERTIES LABELS system DISCOVERY_TIMEOUT 60)

# mwd-probe-host (the MCU images' processing on the host) against mwd-sim and mwd-decode, and its
# error paths: the MCU tests compare the images with it under QEMU.
add_executable(mwd_probe_host_tests system/test_probe_host.cpp)
target_link_libraries(mwd_probe_host_tests PRIVATE GTest::gtest_main mwd_warnings)
target_compile_definitions(mwd_probe_host_tests PRIVATE MWD_SIM_EXE="$<TARGET_FILE:mwd-sim>"
  MWD_PROBE_HOST_EXE="$<TARGET_FILE:mwd-probe-host>" MWD_DECODE_EXE="$<TARGET_FILE:mwd-decode>")
add_dependencies(mwd_probe_host_tests mwd-sim mwd-probe-host mwd-decode)
gtest_discover_tests(mwd_probe_host_tests PROPERTIES LABELS system DISCOVERY_TIMEOUT 60)

# The host tools' output files, option bounds and stop signals (S12): mwd-sim, mwd-probe-host, mwd-soak.
add_executable(mwd_host_output_tests system/test_host_outputs.cpp)
target_link_libraries(mwd_host_output_tests PRIVATE GTest::gtest_main mwd_warnings)
target_compile_definitions(mwd_host_output_tests PRIVATE MWD_SIM_EXE="$<TARGET_FILE:mwd-sim>"
  MWD_PROBE_HOST_EXE="$<TARGET_FILE:mwd-probe-host>" MWD_SOAK_EXE="$<TARGET_FILE:mwd-soak>")
add_dependencies(mwd_host_output_tests mwd-sim mwd-probe-host mwd-soak)
gtest_discover_tests(mwd_host_output_tests PROPERTIES LABELS system DISCOVERY_TIMEOUT 60)

# Garbage into the real binaries (S8): mwd-decode, mwd-sim replay, mwd-probe-host never crash or hang.
add_executable(mwd_garbage_tests system/test_garbage.cpp)
target_link_libraries(mwd_garbage_tests PRIVATE GTest::gtest_main mwd_warnings)
target_compile_definitions(mwd_garbage_tests PRIVATE MWD_SIM_EXE="$<TARGET_FILE:mwd-sim>"
  MWD_DECODE_EXE="$<TARGET_FILE:mwd-decode>" MWD_PROBE_HOST_EXE="$<TARGET_FILE:mwd-probe-host>")
add_dependencies(mwd_garbage_tests mwd-sim mwd-decode mwd-probe-host)
gtest_discover_tests(mwd_garbage_tests PROPERTIES LABELS system DISCOVERY_TIMEOUT 60)

# Fuzzers (libFuzzer needs clang; the main build uses g++): a script builds them with clang++ into
# the build tree and runs each for MWD_FUZZ_SECONDS (default 20) on its corpus in tests/fuzz/corpus.
find_program(MWD_CLANGXX NAMES clang++-14 clang++)
if(MWD_CLANGXX)
  option(MWD_FUZZ "Build and run the libFuzzer targets in ctest (label fuzz)" ON)
else()
  option(MWD_FUZZ "Build and run the libFuzzer targets in ctest (label fuzz)" OFF)
endif()
if(MWD_FUZZ)
  if(NOT MWD_CLANGXX)
    message(FATAL_ERROR "MWD_FUZZ=ON needs clang++ (apt-get install clang-14 libclang-rt-14-dev)")
  endif()
  # Where the fuzzer binaries and their grown corpora go. They are built by clang++ with their own
  # flags (-fsanitize=fuzzer,address,undefined), independent of the preset: host-asan points this
  # at the host preset's directory and reuses the binaries instead of compiling them twice.
  set(MWD_FUZZ_DIR ${CMAKE_BINARY_DIR}/fuzz CACHE PATH "Fuzzer binaries and grown corpora")
  foreach(target candump frame_decode command sample_log replay raw_log calib_blob calib_json scenario dbc
                 cli_values)
    add_test(NAME fuzz_${target}
      COMMAND bash ${CMAKE_SOURCE_DIR}/tests/fuzz/run_fuzz.sh ${MWD_CLANGXX} ${MWD_FUZZ_DIR} ${target})
    set_tests_properties(fuzz_${target} PROPERTIES LABELS fuzz TIMEOUT 600)
  endforeach()
endif()

# The MCU images' code table is what the simulator produces today (tests/mcu/regen_code_table.sh).
add_test(NAME mcu_code_table_current
  COMMAND bash -c "bash ${CMAKE_SOURCE_DIR}/tests/mcu/regen_code_table.sh $<TARGET_FILE:mwd-sim> ${CMAKE_CURRENT_BINARY_DIR}/code_table.hpp && diff -q ${CMAKE_CURRENT_BINARY_DIR}/code_table.hpp ${CMAKE_SOURCE_DIR}/firmware/app/code_table.hpp && echo 'code table current'")
set_tests_properties(mcu_code_table_current PROPERTIES LABELS system)

# Soak (S8): the whole firmware loop for 2e5 frames (README quotes the 1e8-frame run): memory flat,
# counters as the injected faults predict, no flag outside a fault window, every angle finite.
add_test(NAME soak_short COMMAND mwd-soak --frames 200000)
add_test(NAME soak_short_fixed COMMAND mwd-soak --frames 40000 --scalar fixed --profile stick_slip)
# ...and it can fail: a wrong reference field raises B_TOTAL with no fault behind it.
add_test(NAME soak_reports_a_flag_without_a_cause COMMAND mwd-soak --frames 20000 --ref-btotal-error-nT 2000)
set_tests_properties(soak_reports_a_flag_without_a_cause PROPERTIES
  PASS_REGULAR_EXPRESSION "FAIL frame [0-9]+ at t [0-9.]+ s: flag B_TOTAL without a cause")
set_tests_properties(soak_short soak_short_fixed soak_reports_a_flag_without_a_cause PROPERTIES LABELS system TIMEOUT 900)

# S8: every row of the fault catalogue (docs/fault-catalogue.md) names tests that exist.
add_test(NAME fault_catalogue_rows_have_tests
  COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/check_fault_catalogue.py ${CMAKE_SOURCE_DIR})
set_tests_properties(fault_catalogue_rows_have_tests PROPERTIES LABELS unit)

# S11: the include rules between the layers (hal <- firmware <- boards <- applications, algo
# sealed; the table in scripts/check_includes.py) over the source tree, and the check's self-test:
# a fake tree with one violation of each rule, each reported, and a clean tree that passes.
add_test(NAME include_rules
  COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/scripts/check_includes.py ${CMAKE_SOURCE_DIR})
add_test(NAME include_rules_selftest
  COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/scripts/check_includes.py --self-test)
set_tests_properties(include_rules include_rules_selftest PROPERTIES LABELS unit)

# The accuracy acceptance of `auto` (README "Dynamic correction"): mwd-bench dynamic --quick (slots
# 1 and 2 ms, every Table 1 variant, noise-free and noisy) exits 3 when a line fails.
if(TARGET mwd-bench)
  add_test(NAME bench_dynamic_acceptance
           COMMAND mwd-bench dynamic --quick --json ${CMAKE_CURRENT_BINARY_DIR}/bench_dynamic_quick.json)
  set_tests_properties(bench_dynamic_acceptance PROPERTIES LABELS system TIMEOUT 600)
  # The directional module's acceptance (docs/performance.md, S9): rpm, stick-slip, vibration and
  # the drilling timeline's surveys; exits 1 when a line fails.
  add_test(NAME bench_directional_acceptance
           COMMAND mwd-bench directional --json ${CMAKE_CURRENT_BINARY_DIR}/bench_directional.json)
  set_tests_properties(bench_directional_acceptance PROPERTIES LABELS system TIMEOUT 900)
endif()

# Static analysis (scripts/lint.sh): clang-tidy with .clang-tidy and cppcheck with
# tests/lint/cppcheck-suppressions.txt on every project translation unit of this build's compile
# database; any finding fails. Once per CI run: in the host preset only (not host-asan).
if(MWD_BOARD STREQUAL "host" AND NOT MWD_SANITIZE)
  # clang-tidy takes 13 to 19 min on the shared 2-core machine (docs/static-analysis.md, Result).
  add_test(NAME lint_clang_tidy COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/lint.sh clang-tidy ${CMAKE_BINARY_DIR})
  set_tests_properties(lint_clang_tidy PROPERTIES LABELS lint TIMEOUT 3600)
  add_test(NAME lint_cppcheck COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/lint.sh cppcheck ${CMAKE_BINARY_DIR})
  set_tests_properties(lint_cppcheck PROPERTIES LABELS lint TIMEOUT 1800)
endif()
