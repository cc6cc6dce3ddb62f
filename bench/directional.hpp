#pragma once
namespace mwd::bench {
/// `mwd-bench directional ...`: argv[1] is "directional".
int directional_main(int argc, char** argv);
}  // namespace mwd::bench
