target_sources(forcelab_lib PRIVATE cases.cpp conformance.cpp stability.cpp sweep.cpp)
