#pragma once
// ThreadCount: the OpenMP thread count for a scope. It sets the count (if one is given) and puts back the
// count of before when the scope ends, by return or by exception.
#include <omp.h>

namespace forcelab {

class ThreadCount {
 public:
  // threads > 0: run the scope's parallel regions on that many threads; 0: leave the count as it is.
  explicit ThreadCount(int threads = 0) : before_(omp_get_max_threads()) {
    if (threads > 0) omp_set_num_threads(threads);
  }
  ~ThreadCount() { omp_set_num_threads(before_); }
  ThreadCount(const ThreadCount&) = delete;
  ThreadCount& operator=(const ThreadCount&) = delete;

 private:
  int before_;
};

}  // namespace forcelab
