#include "core/parallel.hpp"

#include <algorithm>
#include <atomic>

#include <tbb/info.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

namespace qcd {

// oneTBB runs the loop (issue 20: no hand-written thread pool). An arena of
// `threads` bounds the concurrency; inside it `threads` tasks take the items
// in index order from one counter, so the longest item, placed first by the
// callers that sort by cost, starts first whatever the thread count. Results
// are written by index, never in completion order. An exception in f stops
// the other tasks taking new items and is rethrown here.
void parallel_for(int n, int threads, const std::function<void(int)>& f) {
  // More threads than the machine has cores only oversubscribe it (and oneTBB
  // warns on stderr that it ignores the request).
  threads = std::max(1, std::min({threads, n, tbb::info::default_concurrency()}));
  if (threads == 1) {
    for (int i = 0; i < n; ++i) f(i);
    return;
  }
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::task_group group;
    for (int t = 0; t < threads; ++t)
      group.run([&] {
        try {
          for (int i = next++; i < n && !failed.load(); i = next++) f(i);
        } catch (...) {
          failed.store(true);
          throw;
        }
      });
    group.wait();
  });
}

}  // namespace qcd
