cmake_minimum_required(VERSION 3.25)
project(forcelab VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(FORCELAB_NATIVE "Tune for the build machine's CPU (-march=native; the pair loops then compile for its
       best SIMD target only)" OFF)
option(FORCELAB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FORCELAB_MPI "Build with MPI where it is found (Open MPI: mpirun -np K forcelab ...)" ON)
option(FORCELAB_FUZZ "Build the libFuzzer targets (fuzz/; clang, with FORCELAB_SANITIZE) and nothing else" OFF)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
# The installed executables find the installed library beside them.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

# Every dependency is a Debian package; nothing is downloaded.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(Catch2 2 REQUIRED)
find_package(benchmark REQUIRED)
find_package(hwy 1.0 REQUIRED)
find_package(ZLIB REQUIRED)
# MPI is optional: without it (or with FORCELAB_MPI off) forcelab is one process and its MPI tests are
# skipped, saying why.
if(FORCELAB_MPI AND NOT FORCELAB_FUZZ)
  find_package(MPI COMPONENTS CXX)
endif()
set(FORCELAB_HAVE_MPI ${MPI_CXX_FOUND})

# Flags for every forcelab target: warnings, and -fno-math-errno so that std::sqrt compiles to one
# instruction (nothing here reads errno after a math function).
add_library(forcelab_flags INTERFACE)
target_compile_options(forcelab_flags INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                                -Wno-sign-conversion -fno-math-errno)
if(FORCELAB_NATIVE)
  target_compile_options(forcelab_flags INTERFACE -march=native)
endif()
if(FORCELAB_SANITIZE)
  target_compile_options(forcelab_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                     -fno-sanitize-recover=undefined)
  target_link_options(forcelab_flags INTERFACE -fsanitize=address,undefined)
endif()
if(FORCELAB_FUZZ)  # coverage for libFuzzer in everything forcelab compiles
  # clang reports each `omp simd` loop it leaves scalar (-Wpass-failed): the fuzzer's build needs no speed.
  target_compile_options(forcelab_flags INTERFACE -fsanitize=fuzzer-no-link -Wno-pass-failed)
endif()

# What the library's parts compile with, and its users with them: the include paths, C++20, and
# -ffp-contract=off, so that no a * b + c becomes a fused multiply-add on a target that has one and not
# on another: every SIMD target rounds the same operations, and results are the same bits on all of them
# (README "SIMD"), in a plug-in's kernels too.
add_library(forcelab_usage INTERFACE)
target_compile_features(forcelab_usage INTERFACE cxx_std_20)
target_compile_options(forcelab_usage INTERFACE -ffp-contract=off)
target_include_directories(forcelab_usage INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                                    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/forcelab>)
target_link_libraries(forcelab_usage INTERFACE Eigen3::Eigen fmt::fmt OpenMP::OpenMP_CXX hwy::hwy)
# The pair loops' SIMD targets (Highway, chosen at run time): AVX-512, AVX2, SSE4 and scalar on x86; SSSE3
# adds nothing over SSE4 for this code, and AVX3_DL (AVX-512 with VNNI and friends) is not compiled since
# float arithmetic gains nothing from it. SVE is left out because the kernels hold vectors in structs,
# which SVE's sizeless types cannot be; NEON is compiled where the compiler targets Arm.
target_compile_definitions(forcelab_usage INTERFACE "HWY_DISABLED_TARGETS=(HWY_SSSE3|HWY_SVE|HWY_SVE2|HWY_SVE_256|HWY_SVE2_128)")
if(FORCELAB_NATIVE)  # the build machine's own target only
  target_compile_definitions(forcelab_usage INTERFACE HWY_COMPILE_ONLY_STATIC)
endif()

# The layers, each folder a target that links only the layers below it (README "Architecture"; the
# `layering` test checks every #include against the same order):
#   core <- grid <- engine <- integrators, models <- validation <- apps
# forcelab_layer(NAME BELOW...) makes the folder NAME's object library; each folder adds its sources.
function(forcelab_layer name)
  add_library(forcelab_${name} OBJECT)
  set_target_properties(forcelab_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(forcelab_${name} PUBLIC forcelab_usage PRIVATE forcelab_flags)
  foreach(below ${ARGN})
    target_link_libraries(forcelab_${name} PUBLIC forcelab_${below})
  endforeach()
endfunction()
forcelab_layer(core)
forcelab_layer(grid core)
forcelab_layer(engine grid)
forcelab_layer(integrators core)
forcelab_layer(models engine)
forcelab_layer(validation models integrators)
forcelab_layer(apps validation)
# The version: `git describe` of the source at configure time, else the project's version.
execute_process(COMMAND git describe --tags --always --dirty WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE FORCELAB_GIT_DESCRIBE OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT FORCELAB_GIT_DESCRIBE)
  set(FORCELAB_GIT_DESCRIBE ${PROJECT_VERSION})
endif()
# Said by --version and written into checkpoints (engine/checkpoint.cpp).
target_compile_definitions(forcelab_engine PRIVATE FORCELAB_VERSION="${FORCELAB_GIT_DESCRIBE}")
target_compile_definitions(forcelab_apps PRIVATE FORCELAB_VERSION="${FORCELAB_GIT_DESCRIBE}")

add_subdirectory(core)
add_subdirectory(grid)
add_subdirectory(engine)
add_subdirectory(models)
add_subdirectory(integrators)
add_subdirectory(validation)
add_subdirectory(apps)

# The library, libforcelab.so: every layer's objects. Shared, so that plug-ins (core/plugin.h) and the
# executables that load them use one copy of it.
add_library(forcelab_lib SHARED)
set_target_properties(forcelab_lib PROPERTIES OUTPUT_NAME forcelab EXPORT_NAME forcelab)
target_link_libraries(forcelab_lib PUBLIC forcelab_usage PRIVATE forcelab_core forcelab_grid forcelab_engine
                                   forcelab_integrators forcelab_models forcelab_validation forcelab_apps)

# The package: cmake --install BUILD --prefix P installs the headers (P/include/forcelab), the library, the
# forcelab command line and P/lib/cmake/forcelab, for find_package(forcelab) (cmake/forcelabConfig.cmake.in).
install(TARGETS forcelab_lib forcelab_usage forcelab EXPORT forcelabTargets)
install(DIRECTORY apps core engine grid integrators models validation
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/forcelab FILES_MATCHING PATTERN "*.h")
install(EXPORT forcelabTargets NAMESPACE forcelab:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/forcelab)
configure_package_config_file(cmake/forcelabConfig.cmake.in ${PROJECT_BINARY_DIR}/forcelabConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/forcelab)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/forcelabConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/forcelabConfig.cmake ${PROJECT_BINARY_DIR}/forcelabConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/forcelab)

if(FORCELAB_FUZZ)
  add_subdirectory(fuzz)
else()
  add_subdirectory(python)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(bench)
endif()
