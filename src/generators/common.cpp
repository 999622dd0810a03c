// Size accounting and the portable uniform draws shared by the generators.
#include "common.hpp"

namespace apsolve {

std::uint64_t ModelSize::bytes() const {
  // group_start and initial per state, row_start and reward per pair, column + value per
  // entry, one std::string object per state name plus its heap part.
  std::uint64_t b = mul_sat(add_sat(states, 1), 8);
  b = add_sat(b, mul_sat(add_sat(pairs, 1), 8));
  b = add_sat(b, mul_sat(nnz, 4 + 8));
  b = add_sat(b, mul_sat(pairs, 8));
  b = add_sat(b, mul_sat(states, 8 + sizeof(std::string)));
  return add_sat(b, name_bytes);
}

double uniform_unit(std::mt19937_64& rng) {
  // The top 53 bits scaled by 2^-53: exact, so identical on every IEEE-754 platform.
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

std::uint64_t uniform_below(std::mt19937_64& rng, std::uint64_t n) {
  // Rejection of the lowest (2^64 mod n) values makes r % n exactly uniform.
  const std::uint64_t threshold = (0 - n) % n;
  for (;;) {
    const std::uint64_t r = rng();
    if (r >= threshold) return r % n;
  }
}

}  // namespace apsolve
