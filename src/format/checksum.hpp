// Internal to src/format: XXH64 (seed 0) fed in pieces, the binary container's checksum.
#pragma once
#include <cstddef>
#include <cstdint>

namespace apsolve::format_detail {

class Xxh64 {
public:
  Xxh64();
  void update(const void* data, std::size_t n);
  std::uint64_t digest() const;

private:
  std::uint64_t acc_[4];
  unsigned char buf_[32];
  std::size_t buffered_ = 0;
  std::uint64_t total_ = 0;
};

}  // namespace apsolve::format_detail
