#include "soydem/thread_split.hpp"

#include <algorithm>

namespace soydem {

void ThreadSplit::prepare(int max_team) {
  const std::size_t n = static_cast<std::size_t>(std::max(1, max_team));
  if (fraction_.size() == n + 1) return;
  fraction_.resize(n + 1);
  for (std::size_t t = 0; t <= n; ++t) fraction_[t] = static_cast<double>(t) / static_cast<double>(n);
  busy_.assign(n, Busy{});
  cost_.assign(n, 0.0);
  team_seen_ = 0;
}

int ThreadSplit::begin(int n, int t, int team) const {
  if (t <= 0) return 0;
  if (t >= team) return n;
  if (static_cast<int>(fraction_.size()) != team + 1)
    return static_cast<int>(share_begin(static_cast<std::size_t>(n), t, team));
  return std::min(n, static_cast<int>(static_cast<double>(n) * fraction_[static_cast<std::size_t>(t)]));
}

void ThreadSplit::record(int t, int team, double seconds, int items) {
  if (t < 0 || static_cast<std::size_t>(t) >= busy_.size()) return;
  busy_[static_cast<std::size_t>(t)] = {seconds, items};
  if (t == 0) team_seen_ = team;
}

void ThreadSplit::rebalance() {
  const int team = team_seen_;
  team_seen_ = 0;
  if (team < 2 || static_cast<int>(fraction_.size()) != team + 1) return;
  const std::size_t nt = static_cast<std::size_t>(team);
  for (std::size_t t = 0; t < nt; ++t)
    if (busy_[t].items <= 0 || !(busy_[t].seconds > 0)) return;  // nothing to learn from
  // Smoothed, so that one step's hiccup (an interrupt, a page fault) moves the ranges little.
  double speed_sum = 0;
  for (std::size_t t = 0; t < nt; ++t) {
    const double c = busy_[t].seconds / busy_[t].items;
    cost_[t] = cost_[t] > 0 ? 0.9 * cost_[t] + 0.1 * c : c;
    speed_sum += 1.0 / cost_[t];
  }
  // No allocation here: this runs twice a step.
  auto share = [&](std::size_t t) { return std::max(0.25 / team, (1.0 / cost_[t]) / speed_sum); };
  double share_sum = 0;
  for (std::size_t t = 0; t < nt; ++t) share_sum += share(t);
  double at = 0;
  for (std::size_t t = 0; t < nt; ++t) {
    fraction_[t] = at;
    at += share(t) / share_sum;
  }
  fraction_[nt] = 1.0;
}

}  // namespace soydem
