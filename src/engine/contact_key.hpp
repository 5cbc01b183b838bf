// The particle contacts' and candidates' key: (body_a, body_b, local sphere a, local sphere b),
// body slots 24 bits each, a body's local sphere indices 8 bits each (a template has at most 255
// spheres). Sorting by key sorts by body pair (key >> 16), then by sub-sphere pair.
#pragma once

#include <cstdint>

namespace soydem::engine {

constexpr int kBodyBits = 24;
constexpr std::uint64_t kMaxBodies = (1ull << kBodyBits) - 1;

inline std::uint64_t pair_key(int body_a, int body_b, int local_a, int local_b) {
  return (static_cast<std::uint64_t>(body_a) << 40) | (static_cast<std::uint64_t>(body_b) << 16) |
         (static_cast<std::uint64_t>(local_a) << 8) | static_cast<std::uint64_t>(local_b);
}
inline int body_a_of(std::uint64_t key) { return static_cast<int>(key >> 40); }
inline int body_b_of(std::uint64_t key) { return static_cast<int>((key >> 16) & kMaxBodies); }
inline int local_a_of(std::uint64_t key) { return static_cast<int>((key >> 8) & 0xff); }
inline int local_b_of(std::uint64_t key) { return static_cast<int>(key & 0xff); }

}  // namespace soydem::engine
