target_sources(forcelab_lib PRIVATE builtin.cpp explicit_euler.cpp leapfrog.cpp rk4.cpp symplectic_euler.cpp)
