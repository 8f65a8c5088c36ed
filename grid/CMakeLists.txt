target_sources(forcelab_grid PRIVATE uniform_grid.cpp)
