add_executable(forcelab forcelab.cpp)
target_link_libraries(forcelab PRIVATE forcelab_lib CLI11::CLI11 forcelab_flags)
