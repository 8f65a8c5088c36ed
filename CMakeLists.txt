cmake_minimum_required(VERSION 3.25)
project(forcelab VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(FORCELAB_NATIVE "Tune for the build machine's CPU (-march=native; the pair loops then compile for its
       best SIMD target only)" OFF)
option(FORCELAB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

# Every dependency is a Debian package; nothing is downloaded.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(Catch2 2 REQUIRED)
find_package(benchmark REQUIRED)
find_package(hwy 1.0 REQUIRED)

# Flags for every forcelab target: warnings; -fno-math-errno so that std::sqrt compiles to one instruction
# (nothing here reads errno after a math function); -ffp-contract=off so that no a * b + c becomes a fused
# multiply-add on a target that has one and not on another: every SIMD target rounds the same operations,
# so results are the same bits on all of them (README "SIMD").
add_library(forcelab_flags INTERFACE)
target_compile_options(forcelab_flags INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                                -Wno-sign-conversion -fno-math-errno -ffp-contract=off)
if(FORCELAB_NATIVE)
  target_compile_options(forcelab_flags INTERFACE -march=native)
endif()
if(FORCELAB_SANITIZE)
  target_compile_options(forcelab_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                     -fno-sanitize-recover=undefined)
  target_link_options(forcelab_flags INTERFACE -fsanitize=address,undefined)
endif()

# The library: core, grid, models, integrators and the validation cases; each folder adds its own sources.
add_library(forcelab_lib STATIC)
target_include_directories(forcelab_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(forcelab_lib PUBLIC Eigen3::Eigen fmt::fmt OpenMP::OpenMP_CXX tomlplusplus::tomlplusplus
                                          hwy::hwy PRIVATE forcelab_flags)
# The pair loops' SIMD targets (Highway, chosen at run time): AVX-512, AVX2, SSE4 and scalar on x86; SSSE3
# adds nothing over SSE4 for this code, and AVX3_DL (AVX-512 with VNNI and friends) is not compiled since
# float arithmetic gains nothing from it. SVE is left out because the kernels hold vectors in structs,
# which SVE's sizeless types cannot be; NEON is compiled where the compiler targets Arm.
target_compile_definitions(forcelab_lib PUBLIC "HWY_DISABLED_TARGETS=(HWY_SSSE3|HWY_SVE|HWY_SVE2|HWY_SVE_256|HWY_SVE2_128)")
if(FORCELAB_NATIVE)  # the build machine's own target only
  target_compile_definitions(forcelab_lib PUBLIC HWY_COMPILE_ONLY_STATIC)
endif()

add_subdirectory(core)
add_subdirectory(grid)
add_subdirectory(engine)
add_subdirectory(models)
add_subdirectory(integrators)
add_subdirectory(validation)
add_subdirectory(apps)

enable_testing()
add_subdirectory(tests)
add_subdirectory(bench)
