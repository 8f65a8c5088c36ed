target_sources(forcelab_lib PRIVATE cases.cpp stability.cpp sweep.cpp)
