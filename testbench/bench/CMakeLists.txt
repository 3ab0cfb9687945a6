# testbench/bench/: Google Benchmark microbenchmarks of the cycle tier's hot code (stage
# functions, timed pipelines, DDR controller). Not part of the default build nor of ctest:
# `cmake --build build --target bench` builds and runs them (docs/performance.md).
find_package(benchmark REQUIRED)
add_executable(vpsim-microbench EXCLUDE_FROM_ALL ${CMAKE_CURRENT_SOURCE_DIR}/micro_bench.cpp)
target_link_libraries(vpsim-microbench PRIVATE vpsim_pipelines vpsim_memory vpsim_sim
                                               benchmark::benchmark)
add_custom_target(bench
                  COMMAND vpsim-microbench --benchmark_repetitions=5
                          --benchmark_report_aggregates_only=true
                  DEPENDS vpsim-microbench
                  USES_TERMINAL
                  COMMENT "vpsim microbenchmarks (CPU time, median of 5 repetitions)")
