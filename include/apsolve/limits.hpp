// Documented size limits and the memory guard every loader, solver and baseline calls
// before allocating (docs/formats.md, "Limits").
#pragma once
#include <cstdint>
#include <string>

#include "apsolve/errors.hpp"  // ResourceError, format_bytes

namespace apsolve {

inline constexpr std::uint64_t kMaxPeriod = 1u << 20;          // L = lcm(c) <= 1,048,576
inline constexpr std::uint64_t kMaxStates = 0xFFFFFFFEull;     // 32-bit column indices
inline constexpr std::uint64_t kMaxActions = 1ull << 31;       // |A| (joint actions)
inline constexpr std::uint64_t kMaxFactors = 63;               // free sets are 64-bit masks
inline constexpr std::uint64_t kMaxPairs = 1ull << 40;         // |S|*|A| rows
inline constexpr unsigned kMaxThreads = 1024;  // more fails in libgomp (thread creation, stacks)

// Default budget: three quarters of the machine's physical memory.
std::uint64_t default_memory_limit();
// The one rule for a memory limit: 0 (unset) means default_memory_limit().
inline std::uint64_t memory_limit_or_default(std::uint64_t limit) {
  return limit ? limit : default_memory_limit();
}

// Throws ResourceError naming `what` and the bytes it would need when bytes > limit.
void check_memory(const std::string& what, std::uint64_t bytes, std::uint64_t limit);

// a*b and a+b that saturate at UINT64_MAX instead of wrapping (for size estimates).
std::uint64_t mul_sat(std::uint64_t a, std::uint64_t b);
std::uint64_t add_sat(std::uint64_t a, std::uint64_t b);

}  // namespace apsolve
