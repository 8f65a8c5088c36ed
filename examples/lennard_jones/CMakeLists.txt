# The Lennard-Jones plug-in, built against an installed forcelab:
#   cmake -S examples/lennard_jones -B build/lj -DCMAKE_PREFIX_PATH=<forcelab's prefix> && cmake --build build/lj
#   forcelab --plugin build/lj/liblennard_jones.so check lennard_jones
cmake_minimum_required(VERSION 3.25)
project(lennard_jones LANGUAGES CXX)
find_package(forcelab REQUIRED)

add_library(lennard_jones MODULE lennard_jones.cpp)
target_link_libraries(lennard_jones PRIVATE forcelab::forcelab)

enable_testing()
add_test(NAME check COMMAND forcelab::cli --plugin $<TARGET_FILE:lennard_jones> check lennard_jones)
add_test(NAME run COMMAND forcelab::cli --plugin $<TARGET_FILE:lennard_jones> run
                          ${CMAKE_CURRENT_SOURCE_DIR}/lennard_jones.toml --steps 50)
