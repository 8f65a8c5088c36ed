# The CLI is a library function (apps/cli.h); the forcelab executable is a thin main over it.
target_sources(forcelab_lib PRIVATE cli.cpp)
# The version: `git describe` of the source at configure time, else the project's version.
execute_process(COMMAND git describe --tags --always --dirty WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE FORCELAB_GIT_DESCRIBE OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT FORCELAB_GIT_DESCRIBE)
  set(FORCELAB_GIT_DESCRIBE ${PROJECT_VERSION})
endif()
target_compile_definitions(forcelab_lib PRIVATE FORCELAB_VERSION="${FORCELAB_GIT_DESCRIBE}")

add_executable(forcelab forcelab.cpp)
target_link_libraries(forcelab PRIVATE forcelab_lib forcelab_flags)
set_target_properties(forcelab PROPERTIES EXPORT_NAME cli)
