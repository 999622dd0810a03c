// Helpers shared by the generator sources (not part of the public API).
#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "apsolve/generators.hpp"
#include "apsolve/limits.hpp"

namespace apsolve::detail {

inline void require(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument(message);
}

inline std::uint64_t resolve_limit(std::uint64_t limit) {
  return memory_limit_or_default(limit);
}

// Heap bytes libstdc++ holds for a string of `length` characters: nothing up to the 15
// characters of the small-string buffer, else the rounded allocation plus malloc's header.
inline std::uint64_t name_heap_bytes(std::uint64_t length) {
  return length <= 15 ? 0 : (length + 1 + 15) / 16 * 16 + 16;
}

inline std::uint64_t decimal_digits(std::uint64_t v) {
  std::uint64_t d = 1;
  while (v >= 10) v /= 10, ++d;
  return d;
}

// Refuses sizes over the documented limits (every generator, before emitting).
inline void check_counts(const std::string& what, const ModelSize& size) {
  require(size.states >= 1 && size.states <= kMaxStates,
          what + ": the number of states exceeds the limit of " + std::to_string(kMaxStates));
  require(size.pairs <= kMaxPairs, what + ": |S|*|A| exceeds the limit of " +
                                       std::to_string(kMaxPairs) + " (state, action) pairs");
}

// The counts, then the in-memory Model's estimate (make_X, before allocating).
inline void check_size(const std::string& what, const ModelSize& size, std::uint64_t limit) {
  check_counts(what, size);
  check_memory(what, size.bytes(), resolve_limit(limit));
}

// A factor with values named by `names` (or "0".."n-1" when `names` is empty).
inline Factor make_factor(std::string name, std::uint32_t values, std::uint32_t persistence,
                          std::vector<std::string> names = {}) {
  return Factor{std::move(name), names.empty() ? index_names(values) : std::move(names),
                persistence};
}

// One value broadcast to `n` entries, or the vector itself when it already has n.
template <class T>
std::vector<T> broadcast(const std::vector<T>& v, std::size_t n, const std::string& option) {
  require(v.size() == 1 || v.size() == n, option + " needs one value or " + std::to_string(n) +
                                              " values, got " + std::to_string(v.size()));
  return v.size() == 1 ? std::vector<T>(n, v[0]) : v;
}

}  // namespace apsolve::detail
