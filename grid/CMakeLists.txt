target_sources(forcelab_grid PRIVATE halo.cpp uniform_grid.cpp)
