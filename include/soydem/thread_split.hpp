// How the engine's parallel loops share their items among the threads: contiguous ranges, so
// that a thread keeps its bodies, groups or candidates (and their cache lines) from step to
// step. The passes that use them give the same bits whatever the ranges are (they do on any
// thread count), so a range may move without changing a result.
#pragma once

#include <cstddef>
#include <vector>

namespace soydem {

// Where thread t's even share of n items begins (t = team: n). The force pass's and the wall
// pass's bodies' sums rely on both using these shares of the bodies.
inline std::size_t share_begin(std::size_t n, int t, int team) {
  return n * static_cast<std::size_t>(t) / static_cast<std::size_t>(team);
}

// Ranges moved from step to step so that the threads take equally long: on a shared machine one
// core may run at two thirds of the other's speed for minutes, and an even split then waits for
// the slower. Each thread records its time in the loop and the size of its range; rebalance()
// then gives each thread a range in proportion to its speed on the last ones (seconds per item,
// smoothed over the steps), none below a quarter of an even share.
class ThreadSplit {
 public:
  void prepare(int max_team);               // sized for up to max_team threads (even at first)
  int begin(int n, int t, int team) const;  // thread t's first item of n (t = team: n)
  void record(int t, int team, double seconds, int items);  // by thread t, inside the loop's region
  void rebalance();                         // after the region, by one thread
  double boundary(int t) const { return fraction_[static_cast<std::size_t>(t)]; }  // in [0, 1]

 private:
  std::vector<double> fraction_;   // team + 1 boundaries, from 0 to 1
  struct alignas(64) Busy {        // a cache line each: every thread writes its own every step
    double seconds = 0;
    int items = 0;
  };
  std::vector<Busy> busy_;         // this step's, per thread
  std::vector<double> cost_;       // seconds per item, smoothed, per thread
  int team_seen_ = 0;
};

}  // namespace soydem
