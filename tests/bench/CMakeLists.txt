# SPDX-License-Identifier: BSD-3-Clause
find_package(benchmark REQUIRED)
add_executable(tsm_bench bench_main.cpp bench_dmp.cpp bench_blend.cpp bench_refine.cpp bench_sim.cpp bench_io.cpp bench_pipeline.cpp ${PROJECT_SOURCE_DIR}/tests/support/alloc_counter.cpp)
target_include_directories(tsm_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(tsm_bench PRIVATE tsm benchmark::benchmark)
if(TSM_TESTS)
  # Only that the suite builds and runs; speed is read from scripts/bench, never asserted.
  add_test(NAME bench.smoke COMMAND tsm_bench --benchmark_min_time=0.001 "--benchmark_filter=-BM_ReadTrajectoryCsv/10000000|BM_MetricInitPaperGrid/10000|Scale/(1000|5000)|BM_Pipeline")
endif()

# The stream loop in process (scripts/stream-load): not a test, a measurement.
add_executable(tsm_stream_harness stream_harness.cpp)
target_link_libraries(tsm_stream_harness PRIVATE tsm)
