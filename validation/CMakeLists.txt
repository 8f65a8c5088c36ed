target_sources(forcelab_validation PRIVATE cases.cpp conformance.cpp plans.cpp stability.cpp sweep.cpp)
