target_sources(forcelab_lib PRIVATE builtin.cpp sph.cpp spring_mass.cpp)
