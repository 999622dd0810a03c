// The one place where large arrays get their memory. On the machines apsolve targets the first
// touch of fresh memory, not the copy into it, dominates loading and the evaluation's row
// copies (docs/benchmarks.md, "Fresh memory"): about 2.3 s per GiB page by page, a third less
// with transparent huge pages, less again with the faults taken by two threads. A block of at
// least kBigBlockBytes is therefore advised for huge pages (its 2 MiB-aligned part) and
// prefaulted by `threads` threads before it is written; smaller blocks, and kernels without
// transparent huge pages or MADV_POPULATE_WRITE, are left to the first write, as any vector.
#pragma once
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

namespace apsolve {

inline constexpr std::size_t kHugePageBytes = std::size_t{2} << 20;
inline constexpr std::size_t kBigBlockBytes = std::size_t{4} << 20;

struct BigBlockAdvice {
  bool huge = false;        // madvise(MADV_HUGEPAGE) took on the 2 MiB-aligned part
  bool prefaulted = false;  // madvise(MADV_POPULATE_WRITE) took on the whole block
};

// Prepares the allocated, not yet written bytes [p, p + bytes) as above (threads 0: the
// machine's cores, for callers outside the solver's threads, such as the loaders).
// Changes no byte: fresh anonymous memory reads as zero before and after. Does nothing below
// kBigBlockBytes; a refusal of the kernel is not an error.
BigBlockAdvice prepare_big_block(void* p, std::size_t bytes, unsigned threads);

// v.resize(n) with the same contents (the old elements, then value-initialised ones) and
// capacity n where it grows. Where it grows into a new block of at least kBigBlockBytes, that
// block is prepared by prepare_big_block before anything is written to it.
template <class T>
void resize_big(std::vector<T>& v, std::size_t n, unsigned threads) {
  static_assert(std::is_trivially_copyable_v<T>, "a big array holds plain numbers");
  if (n <= v.capacity() || n * sizeof(T) < kBigBlockBytes) {
    v.resize(n);
    return;
  }
  std::vector<T> fresh;
  fresh.reserve(n);
  prepare_big_block(fresh.data(), n * sizeof(T), threads);
  fresh.insert(fresh.end(), v.begin(), v.end());
  fresh.resize(n);
  v.swap(fresh);
}

}  // namespace apsolve
