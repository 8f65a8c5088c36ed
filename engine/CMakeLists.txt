target_sources(forcelab_engine PRIVATE checkpoint.cpp decomposition.cpp gather_plan.cpp pair_list.cpp probes.cpp simd.cpp simulation.cpp)
target_link_libraries(forcelab_engine PRIVATE ZLIB::ZLIB)
