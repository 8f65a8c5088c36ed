#pragma once
// The processes of a run under mpirun (Open MPI), and a farm of independent tasks over them. Without
// mpirun, or in a build without MPI (FORCELAB_HAVE_MPI unset), there is one rank and nothing here calls
// MPI: forcelab runs exactly as a single process.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace forcelab {

// MPI for the scope of a command line (cli_main): initialised if the process was started by mpirun and
// MPI is not initialised yet, finalised at the scope's end if it was initialised here. Under K ranks on a
// node the OpenMP threads default to the node's cores over K (OMP_NUM_THREADS, if set, still wins).
class RankSession {
 public:
  RankSession(int& argc, char**& argv);
  ~RankSession();
  RankSession(const RankSession&) = delete;
  RankSession& operator=(const RankSession&) = delete;

 private:
  bool initialised_ = false;
};

// This process's rank and the ranks' count (0 and 1 outside mpirun).
int rank();
int rank_count();
// Whether the build has MPI (FORCELAB_HAVE_MPI).
bool built_with_mpi();
// The ranks mpirun started and this process's among them, from its environment (1 and 0 without mpirun),
// for a build without MPI to refuse to run as K unconnected copies.
int launched_ranks();
int launched_rank();

// Thrown on the ranks where a collective step succeeded when another rank's failed (that rank throws its own
// error): the command ends with exit code 2, its error said once, by the rank that had it.
struct RanksStopped : std::runtime_error {
  RanksStopped() : std::runtime_error("another rank stopped") {}
};
// Runs f on every rank (each calls it), and if it throws on any rank, throws on every rank: its own
// exception on rank 0 where it threw there; on another rank that threw, the error said on stderr with the
// rank, then RanksStopped, as on every rank where f returned. For what may fail on one rank alone, such as
// opening rank 0's output files, before the ranks go on together.
void collectively(const std::function<void()>& f);

// Runs tasks 0 .. count - 1, each once on some rank, handed out one at a time to whichever rank is free
// (rank 0 runs them too, on a second thread, while its first hands them out), so that a long task does not
// hold the rest back. work(k) returns task k's result as bytes; on rank 0, deliver(k, result) is called
// for every k in increasing order, each as soon as it and all before it have come in. On one rank:
// deliver(k, work(k)) for k in order. An exception in work ends the run: on one rank it propagates; on
// several, the rank says what on stderr and MPI_Abort stops every rank.
void farm_tasks(std::size_t count, const std::function<std::string(std::size_t)>& work,
                const std::function<void(std::size_t, const std::string&)>& deliver);

// Collectives over every rank (each calls them alike); on one rank, the value itself.
bool any_rank(bool value);
void min_over_ranks(std::span<double> values);  // each element's least over the ranks (exact)
void max_over_ranks(std::span<double> values);
void sum_over_ranks(std::span<std::int64_t> values);
// Sends `send` to rank `to` while receiving `receive` from rank `from` (MPI_Sendrecv); -1 for no rank on
// either side. The receiver must know how many bytes come.
void shift_bytes(int to, std::span<const std::byte> send, int from, std::span<std::byte> receive);
// to[r] to rank r, for every r; returns what each rank sent this one, by rank.
std::vector<std::string> all_to_all(const std::vector<std::string>& to);
// On rank 0, every rank's bytes in rank order (its own first); elsewhere empty.
std::vector<std::string> gather_to_root(const std::string& bytes);
// Rank `root`'s bytes on every rank.
void broadcast_from(int root, std::string& bytes);

// Floats as the bytes these exchanges carry, and the floats of every rank's bytes, in rank order.
std::string bytes_of(std::span<const float> values);
std::vector<float> concatenated_floats(const std::vector<std::string>& parts);

// Several strings as one result of farm_tasks, and back.
std::string pack_strings(const std::vector<std::string>& parts);
std::vector<std::string> unpack_strings(const std::string& packed);

}  // namespace forcelab
