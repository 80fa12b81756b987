// Thread pools that end cleanly: an exception in any thread (an allocation
// failure, an InputError) is rethrown on the calling thread once every thread
// has finished, instead of std::terminate.
#pragma once
#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace im {

// Runs f(t) for t in [0, n): t = 0 on the calling thread, the others on new
// threads. Users pull their work from a shared counter, so when the system
// refuses to start a thread the others do its share. The first exception
// thrown by any f(t) is rethrown here after all have returned.
template <class F>
void run_threads(int n, F&& f) {
  std::exception_ptr first;
  std::mutex mu;
  auto guarded = [&](int t) {
    try {
      f(t);
    } catch (...) {
      std::lock_guard<std::mutex> lk(mu);
      if (!first) first = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  try {
    pool.reserve(size_t(std::max(0, n - 1)));
    for (int t = 1; t < n; ++t) pool.emplace_back(guarded, t);
  } catch (...) {
  }
  guarded(0);
  for (std::thread& th : pool) th.join();
  if (first) std::rethrow_exception(first);
}

// f(k) for k in [0, n) on `threads` threads (<= 0: one per hardware thread),
// the items handed out in increasing order by an atomic counter; the calling
// thread is one of them. Returns when every item is done (or rethrows the
// first exception, once all threads stopped).
template <class F>
void parallel_for(int n, int threads, F&& f) {
  if (threads <= 0) threads = int(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::max(1, std::min(threads, n));
  std::atomic<int> next{0};
  run_threads(threads, [&](int) {
    for (int k; (k = next.fetch_add(1)) < n;) f(k);
  });
}

}  // namespace im
