target_sources(forcelab_lib PRIVATE cases.cpp sweep.cpp)
