#include "core/distributed.hpp"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <unistd.h>

#include "core/bytes.hpp"
#include "core/parallel.hpp"

#if QCD_WITH_MPI
#include <mpi.h>
#endif

namespace qcd {

namespace {

std::atomic<bool> g_local_stop{false};
int g_rank = 0, g_size = 1;
bool g_mpi = false;      // MPI_Init was called
bool g_stopped = false;  // distributed_stop ran
std::string g_fingerprint;
long g_loop = 0;         // distributed_for calls so far, the same count on every rank
long g_agreement = 0;    // distributed_agree_stop calls so far, likewise

// One rank's part of a chunk [b, e): every item on the local threads, none
// started once `stop` says so. The first failure (lowest index) is kept.
struct ChunkOutcome {
  bool stopped = false;
  int failed_item = -1;
  std::string failure;
  std::exception_ptr exception;  // the failed item's, rethrown as it is in one process
};

ChunkOutcome run_chunk(int b, int e, int threads, const std::function<bool()>& stop,
                       const std::function<std::optional<std::string>(int)>& work,
                       std::vector<std::optional<std::string>>& slots, const std::function<void()>& finished) {
  ChunkOutcome out;
  std::mutex m;
  parallel_for(e - b, threads, [&](int k) {
    const int i = b + k;
    if (stop()) {
      std::lock_guard<std::mutex> lock(m);
      out.stopped = true;
      return;
    }
    try {
      slots[std::size_t(i)] = work(i);
      if (slots[std::size_t(i)] && finished) finished();
    } catch (const std::exception& ex) {
      std::lock_guard<std::mutex> lock(m);
      if (out.failed_item < 0 || i < out.failed_item) {
        out.failed_item = i;
        out.failure = ex.what();
        out.exception = std::current_exception();
      }
    }
  });
  if (stop()) out.stopped = true;
  return out;
}

void local_for(int n, int threads, const std::atomic<bool>* interrupt,
               const std::function<std::optional<std::string>(int)>& work,
               const std::function<void(int, const std::string&)>& accept, const std::function<void(long)>& progress) {
  std::vector<std::optional<std::string>> slots(std::size_t(std::max(0, n)));
  std::mutex m;
  long done = 0;
  const ChunkOutcome c = run_chunk(
      0, std::max(0, n), threads, [&] { return interrupt && interrupt->load(); }, work, slots, [&] {
        if (!progress) return;
        std::lock_guard<std::mutex> lock(m);
        progress(++done);
      });
  if (c.exception) std::rethrow_exception(c.exception);
  for (int i = 0; i < n; ++i)
    if (slots[std::size_t(i)]) accept(i, *slots[std::size_t(i)]);
}

#if QCD_WITH_MPI

enum Tag : int { kRequest = 1, kResults = 2, kAssign = 3, kFinal = 4, kFinish = 5, kAgree = 6, kAgreed = 7 };

struct Message {
  int source = 0, tag = 0;
  std::string bytes;
};

void send(int dest, int tag, const std::string& bytes) {
  if (bytes.size() > std::size_t(0x7fffffff)) throw std::runtime_error("distributed: a message of over 2 GB");
  MPI_Send(bytes.data(), int(bytes.size()), MPI_BYTE, dest, tag, MPI_COMM_WORLD);
}

// Waits by polling with short sleeps: a blocking MPI_Recv spins a core in
// Open MPI, which a rank waiting for rank 0's sequential part would take
// from the ranks that compute.
Message receive(int source) {
  auto pause = std::chrono::microseconds(20);
  for (;;) {
    int flag = 0;
    MPI_Status st;
    MPI_Iprobe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
    if (flag) {
      int count = 0;
      MPI_Get_count(&st, MPI_BYTE, &count);
      Message m;
      m.source = st.MPI_SOURCE;
      m.tag = st.MPI_TAG;
      m.bytes.resize(std::size_t(count));
      MPI_Recv(m.bytes.data(), count, MPI_BYTE, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      return m;
    }
    std::this_thread::sleep_for(pause);
    pause = std::min(pause * 2, std::chrono::microseconds(1000));
  }
}

// A rank other than 0 whose rank 0 has ended the job (it is waiting for a
// loop rank 0 did not enter): leaves quietly.
[[noreturn]] void finish_quietly() {
  MPI_Finalize();
  g_stopped = true;
  std::exit(0);
}

// All results from rank 0 to every rank: a small point-to-point "ready"
// with the size (waited for by polling, so a rank does not spin while rank
// 0 finishes its last chunk), then MPI_Bcast's tree in pieces under 1 GB —
// log2(ranks) steps instead of rank 0 sending every rank the whole set.
void broadcast_final(std::string* bytes) {
  std::uint64_t size = bytes->size();
  if (g_rank == 0) {
    ByteWriter w;
    w.put(size);
    const std::string ready = w.take();
    for (int r = 1; r < g_size; ++r) send(r, kFinal, ready);
  } else {
    Message m = receive(0);
    if (m.tag == kFinish) finish_quietly();
    if (m.tag != kFinal) throw RankFailure("distributed: unexpected message from rank 0");
    ByteReader r(m.bytes);
    r.get(size);
    bytes->resize(size);
  }
  constexpr std::uint64_t kPiece = 1u << 30;
  for (std::uint64_t at = 0; at < size; at += kPiece)
    MPI_Bcast(bytes->data() + at, int(std::min(kPiece, size - at)), MPI_BYTE, 0, MPI_COMM_WORLD);
}


void pack_items(ByteWriter& w, int b, int e, const std::vector<std::optional<std::string>>& slots) {
  w.put(std::int32_t(b)).put(std::int32_t(e));
  for (int i = b; i < e; ++i) w.put(slots[std::size_t(i)]);
}

// Returns how many of the items have a result.
long unpack_items(ByteReader& r, std::vector<std::optional<std::string>>& slots) {
  const auto b = r.get<std::int32_t>(), e = r.get<std::int32_t>();
  if (b < 0 || e > std::int32_t(slots.size()) || b > e) throw std::runtime_error("distributed: items out of range");
  long present = 0;
  for (int i = b; i < e; ++i) {
    r.get(slots[std::size_t(i)]);
    present += slots[std::size_t(i)] ? 1 : 0;
  }
  return present;
}

void worker_for(int n, int threads, const std::atomic<bool>* interrupt,
                const std::function<std::optional<std::string>(int)>& work,
                const std::function<void(int, const std::string&)>& accept) {
  std::vector<std::optional<std::string>> slots(static_cast<std::size_t>(n));
  const auto stop = [&] { return g_local_stop.load() || (interrupt && interrupt->load()); };
  {
    ByteWriter w;
    w.put(std::int64_t(g_loop)).put(std::int32_t(n)).put(g_fingerprint).put(char(stop()));
    send(0, kRequest, w.take());
  }
  for (;;) {
    Message m = receive(0);
    if (m.tag == kFinish) finish_quietly();
    if (m.tag != kAssign) throw RankFailure("distributed: unexpected message from rank 0");
    ByteReader r(m.bytes);
    const auto b = r.get<std::int32_t>(), e = r.get<std::int32_t>();
    if (b < 0) break;
    const ChunkOutcome c = run_chunk(b, e, threads, stop, work, slots, nullptr);
    ByteWriter w;
    w.put(char(c.stopped || stop())).put(std::int32_t(c.failed_item)).put(c.failure);
    pack_items(w, b, e, slots);
    send(0, kResults, w.take());
  }
  std::string final_bytes;
  broadcast_final(&final_bytes);
  ByteReader r(final_bytes);
  const char interrupted = r.get<char>();
  const std::string failure = r.get<std::string>();
  if (!failure.empty()) throw RankFailure(failure);
  unpack_items(r, slots);
  if (interrupted && interrupt) const_cast<std::atomic<bool>*>(interrupt)->store(true);
  for (int i = 0; i < n; ++i)
    if (slots[std::size_t(i)]) accept(i, *slots[std::size_t(i)]);
}

void root_for(int n, int threads, const std::atomic<bool>* interrupt,
              const std::function<std::optional<std::string>(int)>& work,
              const std::function<void(int, const std::string&)>& accept, const std::function<void(long)>& progress) {
  std::vector<std::optional<std::string>> slots(static_cast<std::size_t>(n));
  std::mutex m;
  int next = 0;
  long done = 0;
  bool interrupted = false;  // some rank was stopped
  std::string failure;       // the first failure reported, naming its rank
  const auto stop = [&] {
    if (interrupt && interrupt->load()) return true;
    std::lock_guard<std::mutex> lock(m);
    return interrupted || !failure.empty();
  };
  const auto finished = [&](long k) {
    if (!progress) return;
    done += k;
    progress(done);
  };
  // Guided self-scheduling: a chunk is the larger of the threads and the
  // items left over twice the ranks, so the last chunks are short.
  const auto take = [&]() -> std::pair<int, int> {
    std::lock_guard<std::mutex> lock(m);
    if (next >= n || interrupted || !failure.empty() || (interrupt && interrupt->load())) return {-1, -1};
    const int left = n - next;
    const int c = std::min(left, std::max(std::max(1, threads), left / (2 * g_size)));
    const int b = next;
    next += c;
    return {b, b + c};
  };
  const auto fail = [&](const std::string& why) {
    std::lock_guard<std::mutex> lock(m);
    if (failure.empty()) failure = why;
  };

  // The coordinator answers the other ranks while this thread computes; it
  // alone calls MPI until it is joined (MPI_THREAD_SERIALIZED).
  std::thread coordinator([&] {
    int ended = 0;
    const auto assign = [&](int dest) {
      const auto [b, e] = take();
      ByteWriter w;
      w.put(std::int32_t(b)).put(std::int32_t(e));
      send(dest, kAssign, w.take());
      if (b < 0) ++ended;
    };
    while (ended < g_size - 1) {
      Message msg = receive(MPI_ANY_SOURCE);
      ByteReader r(msg.bytes);
      const std::string rank = "rank " + std::to_string(msg.source);
      if (msg.tag == kRequest) {
        const auto loop = r.get<std::int64_t>();
        const auto items = r.get<std::int32_t>();
        const std::string fingerprint = r.get<std::string>();
        const char stopped = r.get<char>();
        if (fingerprint != g_fingerprint)
          fail(rank + " runs a different job: its command line or the files it names differ from rank 0's");
        else if (loop != g_loop || items != n)
          fail(rank + " reached loop " + std::to_string(loop) + " of " + std::to_string(items) +
               " items where rank 0 has loop " + std::to_string(g_loop) + " of " + std::to_string(n));
        if (stopped) {
          std::lock_guard<std::mutex> lock(m);
          interrupted = true;
        }
      } else if (msg.tag == kResults) {
        const char stopped = r.get<char>();
        const auto failed_item = r.get<std::int32_t>();
        const std::string why = r.get<std::string>();
        const long present = unpack_items(r, slots);  // indices no other rank writes
        if (failed_item >= 0) fail(rank + ": item " + std::to_string(failed_item) + ": " + why);
        std::lock_guard<std::mutex> lock(m);
        if (stopped) interrupted = true;
        finished(present);
      } else {
        fail(rank + ": unexpected message");
      }
      assign(msg.source);
    }
  });

  try {
    for (;;) {
      const auto [b, e] = take();
      if (b < 0) break;
      const ChunkOutcome c = run_chunk(b, e, threads, stop, work, slots, [&] {
        std::lock_guard<std::mutex> lock(m);
        finished(1);
      });
      if (c.failed_item >= 0) fail("rank 0: item " + std::to_string(c.failed_item) + ": " + c.failure);
      if (c.stopped) {
        std::lock_guard<std::mutex> lock(m);
        interrupted = true;
      }
    }
  } catch (...) {
    fail("rank 0: the loop failed");
  }
  coordinator.join();

  const bool any_stop = interrupted || (interrupt && interrupt->load());
  ByteWriter w;
  w.put(char(any_stop)).put(failure);
  if (failure.empty()) pack_items(w, 0, n, slots);
  std::string final_bytes = w.take();
  broadcast_final(&final_bytes);
  if (!failure.empty()) throw RankFailure(failure);
  if (any_stop && interrupt) const_cast<std::atomic<bool>*>(interrupt)->store(true);
  for (int i = 0; i < n; ++i)
    if (slots[std::size_t(i)]) accept(i, *slots[std::size_t(i)]);
}

// distributed_agree_stop under MPI: every rank sends rank 0 its stop flag
// with the agreement's number and the job's fingerprint; rank 0 checks that
// all are at the same agreement and answers every rank with the OR of the
// flags, or with the failure — so that a rank that is elsewhere (in another
// collective) is told, not waited for.
unsigned mpi_agree(unsigned own) {
  unsigned combined = own;
  std::string failure;
  if (g_rank != 0) {
    {
      ByteWriter w;
      w.put(std::int64_t(g_agreement)).put(g_fingerprint).put(own);
      send(0, kAgree, w.take());
    }
    Message m = receive(0);
    if (m.tag == kFinish) finish_quietly();
    if (m.tag != kAgreed)
      throw RankFailure("rank " + std::to_string(g_rank) + " was at a stop agreement when rank 0 sent a message of another step");
    ByteReader r(m.bytes);
    r.get(failure);
    if (!failure.empty()) throw RankFailure(failure);
    r.get(combined);
    return combined;
  }
  for (int q = 1; q < g_size; ++q) {
    Message m = receive(q);
    const std::string rank = "rank " + std::to_string(q);
    if (m.tag != kAgree) {
      if (failure.empty()) failure = rank + " is not at a stop agreement where rank 0 is (it sent a message of another step)";
      continue;
    }
    ByteReader r(m.bytes);
    const auto seq = r.get<std::int64_t>();
    const std::string fingerprint = r.get<std::string>();
    const auto its = r.get<unsigned>();
    if (fingerprint != g_fingerprint && failure.empty())
      failure = rank + " runs a different job: its command line or the files it names differ from rank 0's";
    else if (seq != g_agreement && failure.empty())
      failure = rank + " reached stop agreement " + std::to_string(seq) + " where rank 0 has " + std::to_string(g_agreement);
    combined |= its;
  }
  ByteWriter w;
  w.put(failure).put(combined);
  const std::string answer = w.take();
  for (int q = 1; q < g_size; ++q) send(q, kAgreed, answer);
  if (!failure.empty()) throw RankFailure(failure);
  return combined;
}

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}

int g_error_fd = STDERR_FILENO;

#endif  // QCD_WITH_MPI

}  // namespace

std::atomic<bool>& distributed_local_stop() { return g_local_stop; }

bool distributed_agree_stop(const std::atomic<bool>* interrupt) {
  ++g_agreement;
  unsigned stop = (interrupt && interrupt->load()) || g_local_stop.load() ? 1u : 0u;
#if QCD_WITH_MPI
  if (g_mpi && g_size > 1) stop = mpi_agree(stop);
#endif
  if (stop && interrupt) const_cast<std::atomic<bool>*>(interrupt)->store(true);
  return stop != 0;
}
int distributed_rank() { return g_rank; }
int distributed_size() { return g_size; }

#if QCD_WITH_MPI

bool distributed_with_mpi() { return true; }

void distributed_start(int* argc, char*** argv, const std::string& fingerprint) {
  g_fingerprint = fingerprint;
  if (g_mpi || !launched_by_mpi()) return;
  int provided = 0;
  MPI_Init_thread(argc, argv, MPI_THREAD_SERIALIZED, &provided);
  g_mpi = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_size);
  if (provided < MPI_THREAD_SERIALIZED) {
    if (g_rank == 0) std::fprintf(stderr, "qcd: error: this MPI library does not allow MPI_THREAD_SERIALIZED\n");
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
}

void distributed_quiet() {
  if (g_rank == 0 || g_error_fd != STDERR_FILENO) return;
  // Rank 0 speaks for the job: the other ranks' progress and files are the
  // same and would only repeat it. Their own errors still reach the
  // terminal, through distributed_print_error's copy of stderr.
  g_error_fd = dup(STDERR_FILENO);
  const int null = open("/dev/null", O_WRONLY);
  if (null >= 0) {
    dup2(null, STDOUT_FILENO);
    dup2(null, STDERR_FILENO);
    close(null);
  }
}

void distributed_stop() {
  if (!g_mpi || g_stopped) return;
  if (g_rank == 0)
    for (int r = 1; r < g_size; ++r) send(r, kFinish, std::string());
  MPI_Finalize();
  g_stopped = true;
}

void distributed_abort(int exit_code) {
  if (g_mpi && !g_stopped) MPI_Abort(MPI_COMM_WORLD, exit_code);
  std::exit(exit_code);
}

void distributed_for(int n, int threads, const std::atomic<bool>* interrupt,
                     const std::function<std::optional<std::string>(int)>& work,
                     const std::function<void(int, const std::string&)>& accept,
                     const std::function<void(long)>& progress) {
  ++g_loop;
  if (!g_mpi || g_size == 1) return local_for(n, threads, interrupt, work, accept, progress);
  if (g_rank == 0) return root_for(std::max(0, n), threads, interrupt, work, accept, progress);
  worker_for(std::max(0, n), threads, interrupt, work, accept);
}

void distributed_print_error(const std::string& line) {
  std::string text = g_rank > 0 ? "qcd (rank " + std::to_string(g_rank) + "): " + line + "\n" : line + "\n";
  const ssize_t written = write(g_error_fd, text.data(), text.size());
  (void)written;
}

#else  // built without MPI: one process

bool distributed_with_mpi() { return false; }
void distributed_start(int*, char***, const std::string& fingerprint) { g_fingerprint = fingerprint; }
void distributed_stop() {}
void distributed_abort(int exit_code) { std::exit(exit_code); }

void distributed_for(int n, int threads, const std::atomic<bool>* interrupt,
                     const std::function<std::optional<std::string>(int)>& work,
                     const std::function<void(int, const std::string&)>& accept,
                     const std::function<void(long)>& progress) {
  ++g_loop;
  local_for(n, threads, interrupt, work, accept, progress);
}

void distributed_quiet() {}

void distributed_print_error(const std::string& line) {
  const std::string text = line + "\n";
  const ssize_t written = write(STDERR_FILENO, text.data(), text.size());
  (void)written;
}

#endif

}  // namespace qcd
