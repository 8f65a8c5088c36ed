target_sources(forcelab_integrators PRIVATE builtin.cpp explicit_euler.cpp leapfrog.cpp rk4.cpp symplectic_euler.cpp)
