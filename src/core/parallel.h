// f(k) for k in [0, n) on `threads` threads (<= 0: one per hardware thread),
// the items handed out in increasing order by an atomic counter; the calling
// thread is one of them. Returns when every item is done.
#pragma once
#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

namespace im {

template <class F>
void parallel_for(int n, int threads, F&& f) {
  if (threads <= 0) threads = int(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::max(1, std::min(threads, n));
  std::atomic<int> next{0};
  auto work = [&] {
    for (int k; (k = next.fetch_add(1)) < n;) f(k);
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
}

}  // namespace im
