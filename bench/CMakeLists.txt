add_executable(forcelab_bench step_bench.cpp baseline_sph.cpp vector_peak.cpp)
target_link_libraries(forcelab_bench PRIVATE forcelab_lib benchmark::benchmark forcelab_flags)
target_include_directories(forcelab_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(forcelab_bench PRIVATE FORCELAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Smoke test: the benchmarks build and two short ones run in `make test`, the model's step and then the
# baseline's (the pattern matches the last, so a failure in either fails the test).
add_test(NAME bench_smoke COMMAND forcelab_bench
         "--benchmark_filter=^(BM_Step|BM_BaselineStep)/sph/particles:16384/threads:2/")
set_tests_properties(bench_smoke PROPERTIES PASS_REGULAR_EXPRESSION "BM_BaselineStep/sph/particles:16384/threads:2")
