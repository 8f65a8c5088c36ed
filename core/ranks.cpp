// The ranks of a run and the task farm (core/ranks.h).
#include "core/ranks.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <fmt/core.h>
#include <omp.h>

#ifdef FORCELAB_HAVE_MPI
#define OMPI_SKIP_MPICXX 1  // MPI's C interface only: no C++ bindings to link
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace forcelab {

namespace {

int g_rank = 0, g_count = 1;

#ifdef FORCELAB_HAVE_MPI
// Open MPI's launcher sets these in every process it starts (PMI's for other launchers).
bool launched_by_mpirun() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMIX_RANK") || std::getenv("PMI_RANK");
}

constexpr int kTagResult = 1, kTagTask = 2;

// Waits for every rank without spinning on a core that a rank still at work could use (a blocking
// barrier polls), checking each millisecond.
void quiet_barrier() {
  MPI_Request request;
  MPI_Ibarrier(MPI_COMM_WORLD, &request);
  for (int done = 0;;) {
    MPI_Test(&request, &done, MPI_STATUS_IGNORE);
    if (done) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

[[noreturn]] void abort_every_rank(const char* what) {
  fmt::print(stderr, "forcelab: rank {}: {}\n", g_rank, what);
  std::fflush(stderr);
  MPI_Abort(MPI_COMM_WORLD, 2);
  std::abort();
}

std::string what_of(const std::exception_ptr& error) {
  try {
    std::rethrow_exception(error);
  } catch (const std::exception& e) {
    return e.what();
  } catch (...) {
    return "unknown error";
  }
}

// A rank other than 0: its results to rank 0, a task back, until there is none (task -1).
void farm_worker(const std::function<std::string(std::size_t)>& work) {
  std::int64_t k = -1;
  std::string result;
  for (;;) {
    std::string message(sizeof k, '\0');
    std::memcpy(message.data(), &k, sizeof k);
    message += result;
    MPI_Send(message.data(), int(message.size()), MPI_BYTE, 0, kTagResult, MPI_COMM_WORLD);
    MPI_Recv(&k, 1, MPI_INT64_T, 0, kTagTask, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (k < 0) return;
    try {
      result = work(std::size_t(k));
    } catch (...) {
      abort_every_rank(what_of(std::current_exception()).c_str());
    }
  }
}

// Rank 0: hands out the tasks from its first thread and runs them on a second; delivers in order.
void farm_root(std::size_t count, const std::function<std::string(std::size_t)>& work,
               const std::function<void(std::size_t, const std::string&)>& deliver) {
  std::mutex mutex;
  std::size_t next = 0;
  std::map<std::size_t, std::string> local_results;
  std::exception_ptr local_error;
  auto take = [&]() -> std::int64_t {
    std::lock_guard lock(mutex);
    return next < count ? std::int64_t(next++) : -1;
  };
  std::thread local([&] {
    try {
      for (std::int64_t k; (k = take()) >= 0;) {
        std::string result = work(std::size_t(k));
        std::lock_guard lock(mutex);
        local_results.emplace(std::size_t(k), std::move(result));
      }
    } catch (...) {
      std::lock_guard lock(mutex);
      local_error = std::current_exception();
    }
  });
  std::map<std::size_t, std::string> ready;
  std::size_t delivered = 0;
  int busy_workers = g_count - 1;
  while (delivered < count || busy_workers > 0) {
    bool progressed = false;
    int message = 0;
    MPI_Status status;
    MPI_Iprobe(MPI_ANY_SOURCE, kTagResult, MPI_COMM_WORLD, &message, &status);
    if (message) {
      int bytes = 0;
      MPI_Get_count(&status, MPI_BYTE, &bytes);
      std::string buffer(std::size_t(bytes), '\0');
      MPI_Recv(buffer.data(), bytes, MPI_BYTE, status.MPI_SOURCE, kTagResult, MPI_COMM_WORLD,
               MPI_STATUS_IGNORE);
      std::int64_t k;
      std::memcpy(&k, buffer.data(), sizeof k);
      if (k >= 0) ready.emplace(std::size_t(k), buffer.substr(sizeof k));
      const std::int64_t task = take();
      MPI_Send(&task, 1, MPI_INT64_T, status.MPI_SOURCE, kTagTask, MPI_COMM_WORLD);
      if (task < 0) --busy_workers;
      progressed = true;
    }
    {
      std::lock_guard lock(mutex);
      if (local_error) abort_every_rank(what_of(local_error).c_str());
      ready.merge(local_results);
    }
    for (auto at = ready.find(delivered); at != ready.end(); at = ready.find(delivered)) {
      deliver(delivered, at->second);
      ready.erase(at);
      ++delivered;
      progressed = true;
    }
    if (!progressed) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  local.join();
}
#endif

}  // namespace

RankSession::RankSession(int& argc, char**& argv) {
#ifdef FORCELAB_HAVE_MPI
  int already = 0;
  MPI_Initialized(&already);
  if (!already && launched_by_mpirun()) {
    int provided = 0;
    MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
    initialised_ = true;
  }
  if (!already && !initialised_) return;
  MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_count);
  if (g_count > 1 && !std::getenv("OMP_NUM_THREADS")) {
    MPI_Comm node;
    MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
    int on_node = 1;
    MPI_Comm_size(node, &on_node);
    MPI_Comm_free(&node);
    omp_set_num_threads(std::max(1, omp_get_num_procs() / on_node));
  }
#else
  (void)argc, (void)argv;
#endif
}

RankSession::~RankSession() {
#ifdef FORCELAB_HAVE_MPI
  if (!initialised_) return;
  quiet_barrier();
  MPI_Finalize();
  g_rank = 0, g_count = 1;
#endif
}

int rank() {
  return g_rank;
}
int rank_count() {
  return g_count;
}
bool built_with_mpi() {
#ifdef FORCELAB_HAVE_MPI
  return true;
#else
  return false;
#endif
}

void collectively(const std::function<void()>& f) {
  std::exception_ptr error;
  try {
    f();
  } catch (...) {
    error = std::current_exception();
  }
#ifdef FORCELAB_HAVE_MPI
  if (g_count > 1) {
    int ok = error ? 0 : 1, all = 0;
    MPI_Allreduce(&ok, &all, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    if (all) return;
    if (error && g_rank == 0) std::rethrow_exception(error);
    if (error) fmt::print(stderr, "forcelab: rank {}: {}\n", g_rank, what_of(error));
    throw RanksStopped();
  }
#endif
  if (error) std::rethrow_exception(error);
}

namespace {
int environment_number(const char* name, int otherwise) {
  const char* v = std::getenv(name);
  return v ? std::atoi(v) : otherwise;
}
}  // namespace

int launched_ranks() {
  return environment_number("OMPI_COMM_WORLD_SIZE", environment_number("PMI_SIZE", 1));
}
int launched_rank() {
  return environment_number("OMPI_COMM_WORLD_RANK", environment_number("PMI_RANK", 0));
}

void farm_tasks(std::size_t count, const std::function<std::string(std::size_t)>& work,
                const std::function<void(std::size_t, const std::string&)>& deliver) {
#ifdef FORCELAB_HAVE_MPI
  if (g_count > 1) {
    if (g_rank == 0)
      farm_root(count, work, deliver);
    else
      farm_worker(work);
    return;
  }
#endif
  for (std::size_t k = 0; k < count; ++k) deliver(k, work(k));
}

bool any_rank(bool value) {
#ifdef FORCELAB_HAVE_MPI
  if (g_count > 1) {
    int mine = value ? 1 : 0, any = 0;
    MPI_Allreduce(&mine, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    return any != 0;
  }
#endif
  return value;
}

#ifdef FORCELAB_HAVE_MPI
namespace {
void reduce_doubles(std::span<double> values, MPI_Op op) {
  if (g_count > 1)
    MPI_Allreduce(MPI_IN_PLACE, values.data(), int(values.size()), MPI_DOUBLE, op, MPI_COMM_WORLD);
}
}  // namespace
#endif

void min_over_ranks(std::span<double> values) {
#ifdef FORCELAB_HAVE_MPI
  reduce_doubles(values, MPI_MIN);
#else
  (void)values;
#endif
}

void max_over_ranks(std::span<double> values) {
#ifdef FORCELAB_HAVE_MPI
  reduce_doubles(values, MPI_MAX);
#else
  (void)values;
#endif
}

void sum_over_ranks(std::span<std::int64_t> values) {
#ifdef FORCELAB_HAVE_MPI
  if (g_count > 1)
    MPI_Allreduce(MPI_IN_PLACE, values.data(), int(values.size()), MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD);
#else
  (void)values;
#endif
}

void shift_bytes(int to, std::span<const std::byte> send, int from, std::span<std::byte> receive) {
#ifdef FORCELAB_HAVE_MPI
  if (g_count > 1) {
    MPI_Sendrecv(send.data(), int(send.size()), MPI_BYTE, to < 0 ? MPI_PROC_NULL : to, 3, receive.data(),
                 int(receive.size()), MPI_BYTE, from < 0 ? MPI_PROC_NULL : from, 3, MPI_COMM_WORLD,
                 MPI_STATUS_IGNORE);
    return;
  }
#endif
  (void)to, (void)send, (void)from, (void)receive;
}

std::vector<std::string> all_to_all(const std::vector<std::string>& to) {
#ifdef FORCELAB_HAVE_MPI
  if (g_count > 1) {
    const std::size_t k = std::size_t(g_count);
    std::vector<int> send_counts(k), receive_counts(k), send_at(k), receive_at(k);
    std::string sent;
    for (std::size_t r = 0; r < k; ++r)
      send_at[r] = int(sent.size()), send_counts[r] = int(to[r].size()), sent += to[r];
    MPI_Alltoall(send_counts.data(), 1, MPI_INT, receive_counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
    int total = 0;
    for (std::size_t r = 0; r < k; ++r) receive_at[r] = total, total += receive_counts[r];
    std::string received(std::size_t(total), '\0');
    MPI_Alltoallv(sent.data(), send_counts.data(), send_at.data(), MPI_BYTE, received.data(),
                  receive_counts.data(), receive_at.data(), MPI_BYTE, MPI_COMM_WORLD);
    std::vector<std::string> from(k);
    for (std::size_t r = 0; r < k; ++r)
      from[r] = received.substr(std::size_t(receive_at[r]), std::size_t(receive_counts[r]));
    return from;
  }
#endif
  return to;
}

std::vector<std::string> gather_to_root(const std::string& bytes) {
#ifdef FORCELAB_HAVE_MPI
  if (g_count > 1) {
    const std::size_t k = std::size_t(g_count);
    int size = int(bytes.size());
    std::vector<int> sizes(k), at(k);
    MPI_Gather(&size, 1, MPI_INT, sizes.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
    int total = 0;
    for (std::size_t r = 0; r < k; ++r) at[r] = total, total += sizes[r];
    std::string all(g_rank == 0 ? std::size_t(total) : 0, '\0');
    MPI_Gatherv(bytes.data(), size, MPI_BYTE, all.data(), sizes.data(), at.data(), MPI_BYTE, 0,
                MPI_COMM_WORLD);
    std::vector<std::string> parts;
    if (g_rank == 0)
      for (std::size_t r = 0; r < k; ++r)
        parts.push_back(all.substr(std::size_t(at[r]), std::size_t(sizes[r])));
    return parts;
  }
#endif
  return {bytes};
}

void broadcast_from(int root, std::string& bytes) {
#ifdef FORCELAB_HAVE_MPI
  if (g_count > 1) {
    std::uint64_t size = bytes.size();
    MPI_Bcast(&size, 1, MPI_UINT64_T, root, MPI_COMM_WORLD);
    bytes.resize(size);
    MPI_Bcast(bytes.data(), int(size), MPI_BYTE, root, MPI_COMM_WORLD);
  }
#else
  (void)root, (void)bytes;
#endif
}

std::string bytes_of(std::span<const float> values) {
  return std::string(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(float));
}

std::vector<float> concatenated_floats(const std::vector<std::string>& parts) {
  std::vector<float> all;
  for (const std::string& part : parts) {
    const std::size_t at = all.size();
    all.resize(at + part.size() / sizeof(float));
    std::memcpy(all.data() + at, part.data(), part.size());
  }
  return all;
}

std::string pack_strings(const std::vector<std::string>& parts) {
  std::string packed;
  for (const auto& s : parts) {
    const std::uint64_t n = s.size();
    packed.append(reinterpret_cast<const char*>(&n), sizeof n);
    packed += s;
  }
  return packed;
}

std::vector<std::string> unpack_strings(const std::string& packed) {
  std::vector<std::string> parts;
  for (std::size_t at = 0; at < packed.size();) {
    std::uint64_t n;
    if (packed.size() - at < sizeof n) throw std::invalid_argument("unpack_strings: truncated length");
    std::memcpy(&n, packed.data() + at, sizeof n);
    at += sizeof n;
    if (packed.size() - at < n) throw std::invalid_argument("unpack_strings: truncated string");
    parts.push_back(packed.substr(at, n));
    at += n;
  }
  return parts;
}

}  // namespace forcelab
