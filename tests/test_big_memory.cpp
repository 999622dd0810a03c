// The large-array layer (apsolve/big_memory.hpp): resize_big keeps a vector's contents and
// value-initialises the rest like resize; prepare_big_block changes no byte, advises exactly the
// 2 MiB-aligned part of a big block (checked in /proc/self/smaps), collapses a gathered one into
// huge pages where the kernel can, leaves small blocks alone and shrugs off a kernel's refusal.
#include <doctest/doctest.h>

#include <sys/mman.h>

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

#include "apsolve/big_memory.hpp"

using namespace apsolve;

namespace {
// The line starting with `field` in the /proc/self/smaps entry of the mapping that holds
// address a (empty: none holds it).
std::string smaps_line(std::uintptr_t a, const std::string& field) {
  std::ifstream in("/proc/self/smaps");
  std::string line;
  bool inside = false;
  while (std::getline(in, line)) {
    std::uintptr_t lo = 0, hi = 0;
    char dash = 0;
    std::istringstream head(line);
    if (head >> std::hex >> lo >> dash >> hi && dash == '-') {
      inside = lo <= a && a < hi;
    } else if (inside && line.rfind(field, 0) == 0) {
      return line;
    }
  }
  return {};
}
bool advised_huge(std::uintptr_t a) { return smaps_line(a, "VmFlags:").find(" hg") != std::string::npos; }
// AnonHugePages of the mapping that holds address a, in bytes (0: none holds it).
std::uint64_t anon_huge_bytes(std::uintptr_t a) {
  const std::string line = smaps_line(a, "AnonHugePages:");
  std::uint64_t kb = 0;
  if (!line.empty()) std::istringstream(line.substr(14)) >> kb;  // after "AnonHugePages:"
  return kb * 1024;
}
bool thp_enabled() {
  std::ifstream in("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string s;
  std::getline(in, s);
  return !s.empty() && s.find("[never]") == std::string::npos;
}
}  // namespace

TEST_CASE("big memory: resize_big keeps the contents and value-initialises the tail, small and big") {
  for (const std::size_t n : {std::size_t{1000}, 3 * kBigBlockBytes / sizeof(double) + 3}) {
    std::vector<double> v(517);
    std::iota(v.begin(), v.end(), 1.5);
    resize_big(v, n, 2);
    REQUIRE(v.size() == n);
    if (n * sizeof(double) >= kBigBlockBytes) CHECK(v.capacity() == n);  // a small one grows as resize does
    std::size_t wrong = 0;
    for (std::size_t i = 0; i < n; ++i) wrong += v[i] != (i < 517 ? 1.5 + double(i) : 0.0);
    CHECK(wrong == 0);
    // Within the capacity it is resize: a shrink keeps the first elements, a regrowth zeroes.
    resize_big(v, 10, 2);
    const std::size_t capacity = v.capacity();
    resize_big(v, n, 2);
    CHECK(v.capacity() == capacity);
    CHECK(v[9] == 10.5);
    CHECK(v[10] == 0.0);
    CHECK(v[n - 1] == 0.0);
  }
}

TEST_CASE("big memory: a big block is advised on its 2 MiB-aligned part only, and no byte changes") {
  // 3 huge pages and a bit, starting 12 KiB past a huge-page boundary: whole huge pages 1 and 2.
  const std::size_t span = 6 * kHugePageBytes;
  void* m = mmap(nullptr, span, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  REQUIRE(m != MAP_FAILED);
  const auto base = reinterpret_cast<std::uintptr_t>(m);
  const std::uintptr_t h = (base + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
  auto* block = reinterpret_cast<unsigned char*>(h + 12 * 1024);
  const std::size_t bytes = 3 * kHugePageBytes + 5000;
  for (std::size_t i = 0; i < bytes; i += 4096) block[i] = static_cast<unsigned char>(i / 4096 + 1);  // some written pages
  const BigBlockAdvice advice = prepare_big_block(block, bytes, 2);
  if (thp_enabled()) {
    CHECK(advice.huge);
    CHECK(advised_huge(h + kHugePageBytes));      // the first whole huge page inside
    CHECK(advised_huge(h + 3 * kHugePageBytes - 1));  // the last
    CHECK_FALSE(advised_huge(h));                     // the partial huge page at the start
    CHECK_FALSE(advised_huge(h + 3 * kHugePageBytes));  // the partial one at the end
  }
  std::size_t wrong = 0;
  for (std::size_t i = 0; i < bytes; ++i) wrong += block[i] != (i % 4096 == 0 ? static_cast<unsigned char>(i / 4096 + 1) : 0);
  CHECK(wrong == 0);
  munmap(m, span);
}

TEST_CASE("big memory: small blocks are left alone, and a refusing kernel is no error") {
  std::vector<char> small(kBigBlockBytes - 1, 'x');
  const BigBlockAdvice none = prepare_big_block(small.data(), small.size(), 2);
  CHECK_FALSE(none.huge);
  CHECK_FALSE(none.prefaulted);
  CHECK_FALSE(advised_huge(reinterpret_cast<std::uintptr_t>(small.data()) + kHugePageBytes));
  CHECK(prepare_big_block(nullptr, kBigBlockBytes, 2).huge == false);
  // Read-only memory cannot be prefaulted for writing: the kernel refuses, the call returns.
  const std::size_t bytes = 2 * kBigBlockBytes;
  void* m = mmap(nullptr, bytes, PROT_READ, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  REQUIRE(m != MAP_FAILED);
  CHECK_FALSE(prepare_big_block(m, bytes, 2).prefaulted);
  const auto* p = static_cast<const unsigned char*>(m);
  CHECK(std::all_of(p, p + bytes, [](unsigned char c) { return c == 0; }));
  munmap(m, bytes);
}

TEST_CASE("big memory: a gathered block is collapsed into huge pages where the kernel can, and no byte changes") {
  // As above, but with pages written at 4 KiB before the advice (the fault took small pages):
  // the collapse copies them, so their bytes must survive it.
  const std::size_t span = 6 * kHugePageBytes;
  void* m = mmap(nullptr, span, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  REQUIRE(m != MAP_FAILED);
  REQUIRE(madvise(m, span, MADV_NOHUGEPAGE) == 0);  // the writes below fault 4 KiB pages
  const auto base = reinterpret_cast<std::uintptr_t>(m);
  const std::uintptr_t h = (base + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
  auto* block = reinterpret_cast<unsigned char*>(h + 12 * 1024);
  const std::size_t bytes = 3 * kHugePageBytes + 5000;
  for (std::size_t i = 0; i < bytes; i += 4096) block[i] = static_cast<unsigned char>(i / 4096 + 7);
  REQUIRE(anon_huge_bytes(h + kHugePageBytes) == 0);
  const BigBlockAdvice advice = prepare_big_block(block, bytes, 2, BigAccess::gathered);
  if (advice.collapsed) {  // both whole huge pages inside are now huge, the partial ones not
    CHECK(advice.huge);
    CHECK(anon_huge_bytes(h + kHugePageBytes) >= 2 * kHugePageBytes);
  } else {
    MESSAGE("MADV_COLLAPSE not taken here (kernel before 6.1, THP off, or no free huge page)");
  }
  // A streamed block is not collapsed.
  std::vector<double> streamed;
  streamed.reserve(kBigBlockBytes);
  CHECK_FALSE(prepare_big_block(streamed.data(), kBigBlockBytes * sizeof(double), 2).collapsed);
  std::size_t wrong = 0;
  for (std::size_t i = 0; i < bytes; ++i) wrong += block[i] != (i % 4096 == 0 ? static_cast<unsigned char>(i / 4096 + 7) : 0);
  CHECK(wrong == 0);
  munmap(m, span);
}
