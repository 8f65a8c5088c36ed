# The CLI is a library function (apps/cli.h); the forcelab executable is a thin main over it.
target_sources(forcelab_apps PRIVATE cli.cpp)
target_link_libraries(forcelab_apps PRIVATE CLI11::CLI11)
add_executable(forcelab forcelab.cpp)
target_link_libraries(forcelab PRIVATE forcelab_lib forcelab_flags)
set_target_properties(forcelab PROPERTIES EXPORT_NAME cli)
