#pragma once
/// Work shared between the processes of `mpirun -np N qcd …` (issue 20).
///
/// Every rank runs the same command on the same case and keeps the same
/// state (SPMD): the sequential parts run on every rank, and the loops over
/// independent items — Monte Carlo runs, falsification screen points — are
/// shared out. Rank 0 hands out chunks of item indices to whichever rank asks
/// (guided self-scheduling: chunks shrink as the loop empties, so no rank
/// waits long at its end) and computes chunks itself; every rank then
/// receives every item's result, as bytes, and accepts them in index order.
/// Because an item's result does not depend on where it was computed, every
/// rank ends each loop with the bits a one-process run has, and rank 0's
/// files are byte-identical to it.
///
/// Without mpirun/srun (or built without MPI) distributed_for() is
/// parallel_for() over the local threads, and the same binary runs alone.
#include <atomic>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>

namespace qcd {

/// Starts MPI when the process was launched by an MPI launcher (mpirun,
/// srun: its environment says so), otherwise does nothing. Call once, first
/// thing in main. `fingerprint` identifies the job (command line and the
/// contents of the files it names): every rank must have the same one.
void distributed_start(int* argc, char*** argv, const std::string& fingerprint);

/// Ends MPI. On rank 0 it first tells every other rank that the job is over
/// (one still waiting for a loop rank 0 did not enter, after an interrupt,
/// leaves instead of hanging). Idempotent; no-op without MPI.
void distributed_stop();

/// On ranks other than 0: stdout and stderr go to /dev/null from here on
/// (rank 0 speaks for the job; errors still reach the terminal through
/// distributed_print_error). Called once the command line is parsed, so
/// that a rank's own usage error is seen.
void distributed_quiet();

/// Writes one line of an error to the terminal: on rank 0 its stderr, on the
/// others (whose stderr is silenced) a copy kept at start, prefixed
/// "qcd (rank R): ".
void distributed_print_error(const std::string& line);

/// A rank other than 0 failed outside a loop: ends the whole job at once
/// (MPI_Abort names the rank) rather than leaving rank 0 waiting.
[[noreturn]] void distributed_abort(int exit_code);

int distributed_rank();  ///< 0 without MPI
int distributed_size();  ///< 1 without MPI
bool distributed_with_mpi();  ///< built with MPI (whether or not launched by mpirun)

/// Set by a signal on a rank other than 0: that rank stops taking items, and
/// rank 0 learns it at the next chunk and ends the loop on every rank as
/// interrupted. (A rank's own interrupt flag only changes through the loops,
/// so every rank takes the same path through the command.)
std::atomic<bool>& distributed_local_stop();

/// An item threw on some rank, or the ranks disagree on the job: what()
/// names the rank and the item.
struct RankFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Runs work(i) for i in [0, n) over the ranks, `threads` threads each, then
/// calls accept(i, bytes) on every rank for every item whose work returned
/// bytes, in index order. work returns nullopt for an item it left undone
/// (interrupted). Items are not started once *interrupt (may be null) is set;
/// set on any rank, *interrupt is set on every rank when the loop returns
/// (const to the libraries that poll it, it is the command's own flag: the
/// loop stores through it).
/// `progress` (may be null) is called on rank 0 with the number of items
/// finished, from one thread at a time. Throws RankFailure when work threw on
/// any rank (on every rank, with the same message). Not nested: an item's
/// work must not start another distributed_for (under mpirun rank 0 would
/// name the rank whose loop count disagrees).
void distributed_for(int n, int threads, const std::atomic<bool>* interrupt,
                     const std::function<std::optional<std::string>(int)>& work,
                     const std::function<void(int, const std::string&)>& accept,
                     const std::function<void(long)>& progress = nullptr);

/// Whether some rank was asked to stop (its *interrupt, or on a rank other
/// than 0 distributed_local_stop()); when one was, *interrupt is set on
/// every rank. A collective, for the points where the ranks must take the
/// same path (a stage that the next collective belongs to). Alone:
/// interrupt && *interrupt.
bool distributed_agree_stop(const std::atomic<bool>* interrupt);

}  // namespace qcd
