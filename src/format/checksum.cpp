// XXH64 as specified in github.com/Cyan4973/xxHash/blob/dev/doc/xxhash_spec.md, seed 0.
#include "checksum.hpp"

#include <cstring>

#include "apsolve/format.hpp"

namespace apsolve::format_detail {

namespace {
constexpr std::uint64_t P1 = 0x9E3779B185EBCA87ull, P2 = 0xC2B2AE3D27D4EB4Full,
                        P3 = 0x165667B19E3779F9ull, P4 = 0x85EBCA77C2B2AE63ull,
                        P5 = 0x27D4EB2F165667C5ull;
std::uint64_t rotl(std::uint64_t x, int r) { return (x << r) | (x >> (64 - r)); }
std::uint64_t load64(const unsigned char* p) {
  std::uint64_t v;
  std::memcpy(&v, p, 8);  // the container is little-endian, and so is every host it runs on
  return v;
}
std::uint32_t load32(const unsigned char* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}
std::uint64_t round(std::uint64_t acc, std::uint64_t lane) {
  return rotl(acc + lane * P2, 31) * P1;
}
std::uint64_t merge(std::uint64_t acc, std::uint64_t v) { return (acc ^ round(0, v)) * P1 + P4; }
}  // namespace

Xxh64::Xxh64() : acc_{P1 + P2, P2, 0, 0ull - P1} {}

void Xxh64::update(const void* data, std::size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  total_ += n;
  if (buffered_ > 0) {
    const std::size_t take = n < 32 - buffered_ ? n : 32 - buffered_;
    std::memcpy(buf_ + buffered_, p, take);
    buffered_ += take, p += take, n -= take;
    if (buffered_ < 32) return;
    for (int i = 0; i < 4; ++i) acc_[i] = round(acc_[i], load64(buf_ + 8 * i));
    buffered_ = 0;
  }
  for (; n >= 32; p += 32, n -= 32)
    for (int i = 0; i < 4; ++i) acc_[i] = round(acc_[i], load64(p + 8 * i));
  std::memcpy(buf_, p, n);
  buffered_ = n;
}

std::uint64_t Xxh64::digest() const {
  std::uint64_t h;
  if (total_ >= 32) {
    h = rotl(acc_[0], 1) + rotl(acc_[1], 7) + rotl(acc_[2], 12) + rotl(acc_[3], 18);
    for (int i = 0; i < 4; ++i) h = merge(h, acc_[i]);
  } else {
    h = P5;
  }
  h += total_;
  const unsigned char* p = buf_;
  std::size_t n = buffered_;
  for (; n >= 8; p += 8, n -= 8) h = rotl(h ^ round(0, load64(p)), 27) * P1 + P4;
  if (n >= 4) h = rotl(h ^ (std::uint64_t{load32(p)} * P1), 23) * P2 + P3, p += 4, n -= 4;
  for (; n > 0; ++p, --n) h = rotl(h ^ (*p * P5), 11) * P1;
  h ^= h >> 33, h *= P2, h ^= h >> 29, h *= P3, h ^= h >> 32;
  return h;
}

}  // namespace apsolve::format_detail

namespace apsolve {
std::uint64_t xxh64(const void* data, std::size_t size) {
  format_detail::Xxh64 h;
  h.update(data, size);
  return h.digest();
}
}  // namespace apsolve
