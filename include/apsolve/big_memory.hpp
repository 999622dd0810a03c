// The one place where large arrays get their memory. On the machines apsolve targets the first
// touch of fresh memory, not the copy into it, dominates loading and the evaluation's row
// copies (docs/benchmarks.md, "Fresh memory"): about 2.3 s per GiB page by page, a third less
// with transparent huge pages, less again with the faults taken by two threads. A block of at
// least kBigBlockBytes is therefore advised for huge pages (its 2 MiB-aligned part) and
// prefaulted by `threads` threads before it is written; smaller blocks, and kernels without
// transparent huge pages or MADV_POPULATE_WRITE, are left to the first write, as any vector.
// A block the solver gathers from at random (the value tables, the snapshot of W_0) is also
// collapsed into huge pages where the fault got 4 KiB ones: with a 12 GiB model in memory the
// faults' compaction often fails, and 4 KiB pages cost such a table a page walk per gather.
#pragma once
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

namespace apsolve {

inline constexpr std::size_t kHugePageBytes = std::size_t{2} << 20;
inline constexpr std::size_t kBigBlockBytes = std::size_t{4} << 20;

// How a big block is read: streamed (row by row; 4 KiB pages cost little) or gathered at random.
enum class BigAccess { streamed, gathered };

struct BigBlockAdvice {
  bool huge = false;        // madvise(MADV_HUGEPAGE) took on the 2 MiB-aligned part
  bool prefaulted = false;  // madvise(MADV_POPULATE_WRITE) took on the whole block
  bool collapsed = false;   // gathered: madvise(MADV_COLLAPSE) took on the 2 MiB-aligned part
};

// Prepares the allocated, not yet written bytes [p, p + bytes) as above (threads 0: the
// machine's cores, for callers outside the solver's threads, such as the loaders).
// Changes no byte: fresh anonymous memory reads as zero before and after. Does nothing below
// kBigBlockBytes; a refusal of the kernel (or a kernel before 6.1, without MADV_COLLAPSE) is
// not an error.
BigBlockAdvice prepare_big_block(void* p, std::size_t bytes, unsigned threads,
                                 BigAccess access = BigAccess::streamed);

// v.resize(n) with the same contents (the old elements, then value-initialised ones) and
// capacity n where it grows. Where it grows into a new block of at least kBigBlockBytes, that
// block is prepared by prepare_big_block before anything is written to it.
template <class T>
void resize_big(std::vector<T>& v, std::size_t n, unsigned threads, BigAccess access = BigAccess::streamed) {
  static_assert(std::is_trivially_copyable_v<T>, "a big array holds plain numbers");
  if (n <= v.capacity() || n * sizeof(T) < kBigBlockBytes) {
    v.resize(n);
    return;
  }
  std::vector<T> fresh;
  fresh.reserve(n);
  prepare_big_block(fresh.data(), n * sizeof(T), threads, access);
  fresh.insert(fresh.end(), v.begin(), v.end());
  fresh.resize(n);
  v.swap(fresh);
}

}  // namespace apsolve
