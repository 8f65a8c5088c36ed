target_sources(forcelab_lib PRIVATE uniform_grid.cpp)
