include(Catch)

add_executable(forcelab_tests
  main.cpp
  helpers.cpp
  cli_test.cpp
  grid_test.cpp
  integrator_test.cpp
  kernel_test.cpp
  model_invariants_test.cpp
  scene_test.cpp
  skip_paths_test.cpp
  sph_test.cpp
  spring_pair_test.cpp
  ${PROJECT_SOURCE_DIR}/bench/baseline_sph.cpp)
target_link_libraries(forcelab_tests PRIVATE forcelab_lib Catch2::Catch2 forcelab_flags)
target_include_directories(forcelab_tests PRIVATE ${PROJECT_SOURCE_DIR}/bench)
target_compile_definitions(forcelab_tests PRIVATE FORCELAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                  FORCELAB_EXE="$<TARGET_FILE:forcelab>")
add_dependencies(forcelab_tests forcelab)
catch_discover_tests(forcelab_tests)
