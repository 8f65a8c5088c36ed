target_sources(forcelab_core PRIVATE csv_io.cpp diagnostics.cpp error.cpp external.cpp model_testing.cpp parameters.cpp particle_set.cpp plugin.cpp
                                    profile.cpp ranks.cpp scene.cpp state_scan.cpp vtk_io.cpp)
target_link_libraries(forcelab_core PRIVATE tomlplusplus::tomlplusplus ${CMAKE_DL_LIBS})
# Only ranks.cpp sees MPI: nothing else, a plug-in included, needs its headers.
if(FORCELAB_HAVE_MPI)
  set_source_files_properties(ranks.cpp TARGET_DIRECTORY forcelab_core PROPERTIES COMPILE_DEFINITIONS
                              FORCELAB_HAVE_MPI)
  target_link_libraries(forcelab_core PRIVATE MPI::MPI_CXX)
endif()
