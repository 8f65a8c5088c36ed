target_sources(forcelab_lib PRIVATE csv_io.cpp diagnostics.cpp external.cpp parameters.cpp particle_set.cpp
                                    profile.cpp scene.cpp simulation.cpp state_scan.cpp vtk_io.cpp)
