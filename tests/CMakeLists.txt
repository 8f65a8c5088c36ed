include(Catch)

# Plug-ins for the loader's tests: a model that must fail `forcelab check`, an integrator, and three
# libraries it must refuse (no entry point, another ABI, a name forcelab has).
foreach(plugin broken_spring integrator no_entry other_abi clash)
  add_library(test_plugin_${plugin} MODULE plugins/${plugin}.cpp)
  target_link_libraries(test_plugin_${plugin} PRIVATE forcelab_lib forcelab_flags)
endforeach()

# The Lennard-Jones example built in the tree too (against the library target, not the installed package),
# so that the report pipeline's test runs with a plug-in loaded.
add_library(lennard_jones_plugin MODULE ${PROJECT_SOURCE_DIR}/examples/lennard_jones/lennard_jones.cpp)
target_link_libraries(lennard_jones_plugin PRIVATE forcelab_lib)

add_executable(forcelab_tests
  main.cpp
  helpers.cpp
  cli_test.cpp
  guard_test.cpp
  grid_test.cpp
  integrator_test.cpp
  kernel_test.cpp
  kernel_math_test.cpp
  test_models.cpp
  kinds_test.cpp
  integrated_test.cpp
  probes_test.cpp
  periodic_test.cpp
  wcsph_test.cpp
  conformance_test.cpp
  plugin_test.cpp
  scene_test.cpp
  simd_test.cpp
  skip_paths_test.cpp
  sph_test.cpp
  validation_test.cpp
  ${PROJECT_SOURCE_DIR}/bench/baseline_sph.cpp)
target_link_libraries(forcelab_tests PRIVATE forcelab_lib Catch2::Catch2 forcelab_flags)
target_include_directories(forcelab_tests PRIVATE ${PROJECT_SOURCE_DIR}/bench)
target_compile_definitions(forcelab_tests PRIVATE FORCELAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                  FORCELAB_EXE="$<TARGET_FILE:forcelab>"
                                                  FORCELAB_TEST_PLUGIN="$<TARGET_FILE:test_plugin_broken_spring>"
                                                  FORCELAB_LJ_PLUGIN="$<TARGET_FILE:lennard_jones_plugin>")
add_dependencies(forcelab_tests forcelab test_plugin_broken_spring test_plugin_integrator test_plugin_no_entry
                 test_plugin_other_abi test_plugin_clash lennard_jones_plugin)
catch_discover_tests(forcelab_tests)

# The package and a plug-in built outside the tree: the Lennard-Jones example against an installed forcelab.
add_test(NAME plugin_example COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/plugin_example.sh ${PROJECT_BINARY_DIR}
                                     ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/plugin_example
                                     ${FORCELAB_MODULE_PYTHON} ${FORCELAB_PYTHON_SITE})

# The Python module from the build tree (pytest, with Debian's python3 the module is built for).
add_test(NAME python_module
         COMMAND ${FORCELAB_MODULE_PYTHON} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/python/tests)
set_tests_properties(python_module PROPERTIES ENVIRONMENT
  "PYTHONPATH=${PROJECT_BINARY_DIR}/python;FORCELAB_EXE=$<TARGET_FILE:forcelab>;FORCELAB_SOURCE=${PROJECT_SOURCE_DIR};FORCELAB_PLUGIN=$<TARGET_FILE:lennard_jones_plugin>")

# The Python checks run on the Python module's python3 (Debian's, with numpy, matplotlib and VTK).
# The work-precision summary reads the committed sweep and writes its tables and figures.
add_test(NAME work_precision_summary
         COMMAND ${FORCELAB_MODULE_PYTHON} ${PROJECT_SOURCE_DIR}/tests/work_precision_check.py
                 --script ${PROJECT_SOURCE_DIR}/reports/work_precision.py
                 --sweep ${PROJECT_SOURCE_DIR}/reports/results/amd-epyc-2core-avx512/sweep.csv
                 --out ${CMAKE_CURRENT_BINARY_DIR}/work_precision --build ${PROJECT_BINARY_DIR})
# forcelab run --vtk, read back with VTK's own reader (Debian's python3-vtk9) and checked against --dump.
# Every #include in the library's folders against the layers' order, and the CMake targets' links with it.
add_test(NAME layering COMMAND ${FORCELAB_MODULE_PYTHON} ${PROJECT_SOURCE_DIR}/tests/layering_check.py
                               ${PROJECT_SOURCE_DIR})
add_test(NAME vtk_output
         COMMAND ${FORCELAB_MODULE_PYTHON} ${PROJECT_SOURCE_DIR}/tests/vtk_check.py --forcelab $<TARGET_FILE:forcelab>
                 --scene ${PROJECT_SOURCE_DIR}/scenes/validation/dam_break.toml
                 --work ${CMAKE_CURRENT_BINARY_DIR}/vtk_check)
# Checkpoints: resumed runs to the same bits, hostile checkpoint files, SIGKILL at random moments, and
# SIGINT and SIGTERM.
add_test(NAME checkpoint_resume
         COMMAND ${FORCELAB_MODULE_PYTHON} ${PROJECT_SOURCE_DIR}/tests/checkpoint_check.py
                 --forcelab $<TARGET_FILE:forcelab>
                 --scene ${PROJECT_SOURCE_DIR}/scenes/validation/dam_break.toml
                 --work ${CMAKE_CURRENT_BINARY_DIR}/checkpoint_check)
# The seed's two models give the same bits as the committed dumps of tests/data/bits/.
add_test(NAME same_bits
         COMMAND ${FORCELAB_MODULE_PYTHON} ${PROJECT_SOURCE_DIR}/tests/bits_check.py --forcelab $<TARGET_FILE:forcelab>
                 --scenes ${PROJECT_SOURCE_DIR}/scenes/validation --work ${CMAKE_CURRENT_BINARY_DIR}/bits_check)
# Hostile scenes and command lines, generated: exit 0, 2 (one line) or 3, finite output, no hang.
add_test(NAME property_cli
         COMMAND ${FORCELAB_MODULE_PYTHON} ${PROJECT_SOURCE_DIR}/tests/property_check.py --forcelab $<TARGET_FILE:forcelab>
                 --scenes ${PROJECT_SOURCE_DIR}/scenes/validation --work ${CMAKE_CURRENT_BINARY_DIR}/property_check)
# The report pipeline at its tiny size: every section and figure produced and referenced, with the
# Python module's python3 (Debian's: matplotlib, numpy), as make compare runs it.
# With the Lennard-Jones plug-in loaded: it must show in every section, with no validation case.
add_test(NAME report_pipeline
         COMMAND ${FORCELAB_MODULE_PYTHON} ${PROJECT_SOURCE_DIR}/tests/report_check.py
                 --python ${FORCELAB_MODULE_PYTHON} --build ${PROJECT_BINARY_DIR}
                 --out ${CMAKE_CURRENT_BINARY_DIR}/report_tiny --plugin $<TARGET_FILE:lennard_jones_plugin>)

# The committed .clang-format is applied to every source file.
find_program(CLANG_FORMAT clang-format)
if(CLANG_FORMAT)
  file(GLOB_RECURSE FORMATTED_SOURCES CONFIGURE_DEPENDS
       ${PROJECT_SOURCE_DIR}/apps/*.cpp ${PROJECT_SOURCE_DIR}/bench/*.cpp ${PROJECT_SOURCE_DIR}/bench/*.h
       ${PROJECT_SOURCE_DIR}/core/*.cpp ${PROJECT_SOURCE_DIR}/core/*.h ${PROJECT_SOURCE_DIR}/engine/*.cpp
       ${PROJECT_SOURCE_DIR}/engine/*.h ${PROJECT_SOURCE_DIR}/grid/*.cpp
       ${PROJECT_SOURCE_DIR}/grid/*.h ${PROJECT_SOURCE_DIR}/integrators/*.cpp ${PROJECT_SOURCE_DIR}/integrators/*.h
       ${PROJECT_SOURCE_DIR}/models/*.cpp ${PROJECT_SOURCE_DIR}/models/*.h ${PROJECT_SOURCE_DIR}/tests/*.cpp
       ${PROJECT_SOURCE_DIR}/tests/*.h ${PROJECT_SOURCE_DIR}/tests/plugins/*.cpp
       ${PROJECT_SOURCE_DIR}/examples/*.cpp ${PROJECT_SOURCE_DIR}/validation/*.cpp
       ${PROJECT_SOURCE_DIR}/validation/*.h ${PROJECT_SOURCE_DIR}/python/*.cpp ${PROJECT_SOURCE_DIR}/fuzz/*.cpp)
  add_test(NAME clang_format COMMAND ${CLANG_FORMAT} --dry-run -Werror ${FORMATTED_SOURCES})
endif()
# Under mpirun: runs on 2, 3 and 4 ranks with the dumps of 1 rank, sweeps and stability over 2 and 3 ranks
# equal to the serial ones, and bad input refused by every rank with one line. Skipped (exit 77) in a build without MPI. Open MPI refuses to start as root
# unless told twice.
if(FORCELAB_HAVE_MPI)
  add_test(NAME mpi COMMAND ${FORCELAB_MODULE_PYTHON} ${PROJECT_SOURCE_DIR}/tests/mpi_check.py
                            --forcelab $<TARGET_FILE:forcelab> --mpirun ${MPIEXEC_EXECUTABLE}
                            --scenes ${PROJECT_SOURCE_DIR}/scenes/validation --seed ${PROJECT_SOURCE_DIR}/scenes/seed_water.toml
                            --plugin $<TARGET_FILE:lennard_jones_plugin>
                            --plugin-scene ${PROJECT_SOURCE_DIR}/examples/lennard_jones/lennard_jones.toml
                            --work ${CMAKE_CURRENT_BINARY_DIR}/mpi_check)
  set_tests_properties(mpi PROPERTIES ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
else()
  add_test(NAME mpi COMMAND sh -c "echo 'mpi: skipped: forcelab was built without MPI (scripts/install-deps installs Open MPI; FORCELAB_MPI=ON)'; exit 77")
  set_tests_properties(mpi PROPERTIES SKIP_RETURN_CODE 77)
endif()
