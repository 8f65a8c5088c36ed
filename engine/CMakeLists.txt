target_sources(forcelab_lib PRIVATE pair_list.cpp simd.cpp)
