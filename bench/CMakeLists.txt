add_executable(forcelab_bench step_bench.cpp baseline_sph.cpp)
target_link_libraries(forcelab_bench PRIVATE forcelab_lib benchmark::benchmark forcelab_flags)
target_include_directories(forcelab_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(forcelab_bench PRIVATE FORCELAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Smoke test: the benchmarks build and one short one runs in `make test`.
add_test(NAME bench_smoke COMMAND forcelab_bench --benchmark_filter=BM_Step/sph/particles:16384/threads:2)
set_tests_properties(bench_smoke PROPERTIES PASS_REGULAR_EXPRESSION "BM_Step/sph/particles:16384/threads:2")
