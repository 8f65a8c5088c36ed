target_sources(forcelab_core PRIVATE csv_io.cpp diagnostics.cpp error.cpp external.cpp model_testing.cpp parameters.cpp particle_set.cpp plugin.cpp
                                    profile.cpp scene.cpp state_scan.cpp vtk_io.cpp)
target_link_libraries(forcelab_core PRIVATE tomlplusplus::tomlplusplus ${CMAKE_DL_LIBS})
