#include "sweeps/scheduler.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <numeric>
#include <stdexcept>
#include <thread>

namespace gds::sweep {

std::vector<std::size_t> longest_first(const std::vector<double>& cost) {
  std::vector<std::size_t> order(cost.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return cost[a] > cost[b]; });
  return order;
}

namespace {

// A queue from the workers to the writer thread.
class Channel {
 public:
  void push(Outcome&& o) {
    {
      std::lock_guard<std::mutex> l(m_);
      q_.push_back(std::move(o));
    }
    cv_.notify_one();
  }
  void close() {
    {
      std::lock_guard<std::mutex> l(m_);
      closed_ = true;
    }
    cv_.notify_one();
  }
  // Waits up to `timeout` for an outcome; false on timeout, or when closed and drained (done = true).
  bool pop(Outcome& out, std::chrono::duration<double> timeout, bool& done) {
    std::unique_lock<std::mutex> l(m_);
    cv_.wait_for(l, timeout, [&] { return !q_.empty() || closed_; });
    done = false;
    if (q_.empty()) {
      done = closed_;
      return false;
    }
    out = std::move(q_.front());
    q_.pop_front();
    return true;
  }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<Outcome> q_;
  bool closed_ = false;
};

}  // namespace

namespace {

// The writer thread, the worker threads, and the error handling shared by both schedules;
// `loop(body)` runs body(k) for the tasks of this process.
std::size_t schedule(const std::vector<std::size_t>& order, const MultiWork& work,
                     const std::function<void(Outcome&&)>& sink, const ScheduleHooks& hooks,
                     const std::function<void(const std::function<void(long long)>&)>& loop) {
  Channel ch;
  std::atomic<bool> sink_failed{false};
  std::exception_ptr sink_error;
  std::thread writer([&] {
    auto last_tick = std::chrono::steady_clock::now();
    const auto period = std::chrono::duration<double>(hooks.tick_s > 0 ? hooks.tick_s : 0.5);
    while (true) {
      Outcome o;
      bool done = false;
      const bool got = ch.pop(o, period, done);
      if (got && !sink_failed) {
        try {
          sink(std::move(o));
        } catch (...) {
          sink_error = std::current_exception();
          sink_failed = true;
        }
      }
      const auto now = std::chrono::steady_clock::now();
      if (hooks.tick && now - last_tick >= period) {
        hooks.tick();
        last_tick = now;
      }
      if (done) break;
    }
  });

  std::atomic<std::size_t> skipped{0};
  std::exception_ptr work_error;
  std::mutex err_m;
  loop([&](long long k) {
    if (sink_failed || (hooks.stop && hooks.stop())) {
      ++skipped;
      return;
    }
    try {
      work(order[static_cast<std::size_t>(k)], [&](Outcome&& o) { ch.push(std::move(o)); });
    } catch (...) {
      std::lock_guard<std::mutex> l(err_m);
      if (!work_error) work_error = std::current_exception();
      sink_failed = true;  // stop handing out tasks
    }
  });
  ch.close();
  writer.join();
  if (sink_error) std::rethrow_exception(sink_error);
  if (work_error) std::rethrow_exception(work_error);
  return skipped;
}

}  // namespace

std::size_t run_tasks(const std::vector<std::size_t>& order, int threads, const MultiWork& work, const std::function<void(Outcome&&)>& sink,
                      const ScheduleHooks& hooks, const std::function<std::size_t()>& next_task) {
  // no more threads than tasks: each idle one would only hold a stack
  const int nt = static_cast<int>(std::clamp<long long>(threads, 1, std::max<long long>(1, static_cast<long long>(order.size()))));
  if (next_task) {
    const std::size_t n = order.size();
    return schedule(order, work, sink, hooks, [&](const std::function<void(long long)>& body) {
#pragma omp parallel num_threads(nt)
      {
        for (std::size_t k = next_task(); k < n; k = next_task()) body(static_cast<long long>(k));
      }
    });
  }
  const long long n = static_cast<long long>(order.size());
  return schedule(order, work, sink, hooks, [&](const std::function<void(long long)>& body) {
#pragma omp parallel for schedule(dynamic, 1) num_threads(nt)
    for (long long k = 0; k < n; ++k) body(k);
  });
}

namespace {
MultiWork single(const std::function<Outcome(std::size_t)>& work) {
  return [&work](std::size_t i, const Emit& emit) { emit(work(i)); };
}
}  // namespace

std::size_t run_parallel(const std::vector<std::size_t>& order, int threads, const std::function<Outcome(std::size_t)>& work,
                         const std::function<void(Outcome&&)>& sink, const ScheduleHooks& hooks) {
  return run_tasks(order, threads, single(work), sink, hooks);
}

std::size_t run_parallel_global(const std::vector<std::size_t>& order, int threads, const std::function<Outcome(std::size_t)>& work,
                                const std::function<void(Outcome&&)>& sink, const ScheduleHooks& hooks,
                                const std::function<std::size_t()>& next_task) {
  return run_tasks(order, threads, single(work), sink, hooks, next_task);
}

void SettledCache::preload(const SettledState& st) {
  auto e = std::make_shared<Entry>();
  e->state = std::make_shared<const SettledState>(st);
  std::call_once(e->once, [] {});
  std::lock_guard<std::mutex> l(m_);
  entries_[st.key] = e;
}

bool SettledCache::has(std::uint64_t key) {
  std::lock_guard<std::mutex> l(m_);
  return entries_.count(key) > 0;
}

std::shared_ptr<const SettledState> SettledCache::get(const Scene& scene, bool& fresh) {
  const std::uint64_t key = settle_key(scene);
  std::shared_ptr<Entry> e;
  {
    std::lock_guard<std::mutex> l(m_);
    auto& slot = entries_[key];
    if (!slot) slot = std::make_shared<Entry>();
    e = slot;
  }
  fresh = false;
  std::call_once(e->once, [&] {
    fresh = true;
    try {
      auto st = std::make_shared<const SettledState>(settle(scene, false));
      if (st->failure.empty()) e->state = st;
      else e->error = st->failure + " (hint: " + st->hint + ")";
    } catch (const std::exception& ex) {
      e->error = ex.what();
    }
  });
  if (!e->state) {
    fresh = false;
    throw std::runtime_error("settling failed: " + e->error);
  }
  return e->state;
}

}  // namespace gds::sweep
