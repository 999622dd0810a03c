#include "apsolve/limits.hpp"

#include <unistd.h>

#include "apsolve/errors.hpp"

namespace apsolve {

// Read once per process: sysconf(_SC_PHYS_PAGES) is a sysinfo system call, and every solve,
// evaluation and reader resolves an unset limit (a 200-state solve takes 0.2 ms).
std::uint64_t default_memory_limit() {
  static const std::uint64_t limit = [] {
    const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
    if (pages <= 0 || page <= 0) return std::uint64_t{4} << 30;
    return mul_sat(static_cast<std::uint64_t>(pages), static_cast<std::uint64_t>(page)) / 4 * 3;
  }();
  return limit;
}

void check_memory(const std::string& what, std::uint64_t bytes, std::uint64_t limit) {
  if (bytes > limit) throw ResourceError(what, bytes, limit);
}

std::uint64_t mul_sat(std::uint64_t a, std::uint64_t b) {
  std::uint64_t r;
  return __builtin_mul_overflow(a, b, &r) ? UINT64_MAX : r;
}
std::uint64_t add_sat(std::uint64_t a, std::uint64_t b) {
  std::uint64_t r;
  return __builtin_add_overflow(a, b, &r) ? UINT64_MAX : r;
}

}  // namespace apsolve
