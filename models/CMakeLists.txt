target_sources(forcelab_models PRIVATE builtin.cpp sph.cpp spring_mass.cpp wcsph.cpp)
