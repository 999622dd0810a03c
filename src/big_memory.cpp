#include "apsolve/big_memory.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <system_error>
#include <thread>

// glibc 2.36 (Debian 12) lacks the name; Linux 6.1's value (asm-generic/mman-common.h). An older
// kernel refuses it with EINVAL, which prepare_big_block shrugs off.
#if defined(__linux__) && !defined(MADV_COLLAPSE)
#define MADV_COLLAPSE 25
#endif

namespace apsolve {

namespace {
constexpr std::uintptr_t kPageBytes = 4096;
std::uintptr_t round_down(std::uintptr_t x, std::uintptr_t to) { return x & ~(to - 1); }
std::uintptr_t round_up(std::uintptr_t x, std::uintptr_t to) { return round_down(x + to - 1, to); }
}  // namespace

BigBlockAdvice prepare_big_block(void* p, std::size_t bytes, unsigned threads, BigAccess access) {
  BigBlockAdvice advice;
  if (p == nullptr || bytes < kBigBlockBytes) return advice;
  const auto begin = reinterpret_cast<std::uintptr_t>(p), end = begin + bytes;
  // Only whole huge pages inside the block: the advice must not reach a neighbour's memory.
  const std::uintptr_t h0 = round_up(begin, kHugePageBytes), h1 = round_down(end, kHugePageBytes);
  if (h1 > h0) advice.huge = madvise(reinterpret_cast<void*>(h0), h1 - h0, MADV_HUGEPAGE) == 0;
#ifdef MADV_POPULATE_WRITE
  // The faults of the block's pages (4 KiB ones at its unaligned ends), split at huge-page
  // boundaries among the threads; the pages at the ends may be shared with a neighbour, which
  // a prefault does not change.
  const std::uintptr_t p0 = round_down(begin, kPageBytes), p1 = round_up(end, kPageBytes);
  if (threads == 0) threads = std::thread::hardware_concurrency();
  const unsigned n = std::max(1u, std::min<unsigned>(threads, static_cast<unsigned>((p1 - p0) / kBigBlockBytes)));
  std::vector<int> ok(n, 0);
  const auto populate = [&](unsigned i) {
    const std::uintptr_t a = i == 0 ? p0 : round_down(p0 + (p1 - p0) / n * i, kHugePageBytes);
    const std::uintptr_t b = i + 1 == n ? p1 : round_down(p0 + (p1 - p0) / n * (i + 1), kHugePageBytes);
    ok[i] = b <= a || madvise(reinterpret_cast<void*>(a), b - a, MADV_POPULATE_WRITE) == 0;
  };
  std::vector<std::thread> helpers;
  try {
    for (unsigned i = 1; i < n; ++i) helpers.emplace_back(populate, i);
  } catch (const std::system_error&) {  // no thread: the caller's thread does the rest
  }
  for (unsigned i = static_cast<unsigned>(helpers.size()) + 1; i < n; ++i) populate(i);
  populate(0);
  for (std::thread& t : helpers) t.join();
  advice.prefaulted = std::all_of(ok.begin(), ok.end(), [](int x) { return x != 0; });
#endif
#ifdef MADV_COLLAPSE
  // The prefault's huge-page faults fall back to 4 KiB pages where compaction fails (a 12 GiB
  // model fragments memory); the synchronous collapse compacts again and copies the pages (all
  // zero here) into huge ones. On ranges that already are huge pages it only checks them, so a
  // second try (its failures are often transient: EAGAIN) costs little.
  if (access == BigAccess::gathered && advice.huge)
    for (int attempt = 0; attempt < 2 && !advice.collapsed; ++attempt)
      advice.collapsed = madvise(reinterpret_cast<void*>(h0), h1 - h0, MADV_COLLAPSE) == 0;
#endif
  return advice;
}

}  // namespace apsolve
