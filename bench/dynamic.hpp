#pragma once
namespace mwd::bench {
/// `mwd-bench dynamic ...`: argv[1] is "dynamic".
int dynamic_main(int argc, char** argv);
}  // namespace mwd::bench
