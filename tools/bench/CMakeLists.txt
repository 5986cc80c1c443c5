# Benchmarks print figures; they are not tests (benchmarks.md: measure, don't assert times).
find_package(benchmark QUIET)
if(NOT benchmark_FOUND OR NOT TARGET spray_daemon)
  return()
endif()
add_executable(spray-bench-control-step control_step_bench.cpp)
spray_warnings(spray-bench-control-step)
target_link_libraries(spray-bench-control-step PRIVATE spray_daemon benchmark::benchmark)
