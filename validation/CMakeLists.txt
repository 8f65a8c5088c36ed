target_sources(forcelab_lib PRIVATE cases.cpp conformance.cpp plans.cpp stability.cpp sweep.cpp)
