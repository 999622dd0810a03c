// The persistence schedule: free factors per phase, Gamma (Eq. 4) and the fixed/free split,
// checked against a digit-by-digit reference.
#include <doctest/doctest.h>

#include <stdexcept>

#include "apsolve/limits.hpp"
#include "apsolve/schedule.hpp"
#include "reference.hpp"

using apsolve::Schedule;

TEST_CASE("period, counts and the free sets follow t mod c_k") {
  const Schedule sc({2, 3, 2}, {4, 6, 1});
  CHECK(sc.num_actions() == 12);
  CHECK(sc.period() == 12);
  CHECK(sc.free_mask(0) == 0b111);
  CHECK(sc.free_mask(1) == 0b100);
  CHECK(sc.free_mask(4) == 0b101);
  CHECK(sc.free_mask(6) == 0b110);
  CHECK(sc.free_count(6) == 6);
  CHECK(sc.fixed_count(6) == 2);
  CHECK(sc.free_count(0) == 12);
  CHECK(sc.fixed_count(0) == 1);
}

TEST_CASE("Gamma, split and compose agree with the digit-by-digit reference") {
  const std::vector<std::uint32_t> n{3, 2, 4}, c{2, 3, 1};
  const Schedule sc(n, c);
  std::vector<std::uint32_t> fixed_of, base, off;
  for (std::uint32_t t = 0; t < sc.period(); ++t) {
    sc.fixed_part_table(t, fixed_of);
    sc.compose_tables(t, base, off);
    for (std::uint32_t a = 0; a < sc.num_actions(); ++a) {
      CHECK(sc.compose(t, sc.fixed_part(t, a), sc.free_part(t, a)) == a);
      CHECK(fixed_of[a] == sc.fixed_part(t, a));
      CHECK(sc.fixed_part(t, a) < sc.fixed_count(t));
      CHECK(sc.free_part(t, a) < sc.free_count(t));
      for (std::uint32_t b = 0; b < sc.num_actions(); ++b) {
        const std::uint32_t g = sc.project_action(t, a, b);
        CHECK(g == ref::gamma_proj(t, a, b, n, c));
        CHECK(g == base[sc.fixed_part(t, a)] + off[sc.free_part(t, b)]);
      }
    }
  }
}

TEST_CASE("mixed radix: the first factor is most significant") {
  const Schedule sc({2, 3}, {1, 1});
  const std::uint32_t d[] = {1, 2};
  CHECK(sc.encode(d) == 5);
  CHECK(sc.digit(5, 0) == 1);
  CHECK(sc.digit(5, 1) == 2);
}

TEST_CASE("invalid schedules are refused with a reason") {
  CHECK_THROWS_AS(Schedule({2}, {0}), std::invalid_argument);
  CHECK_THROWS_AS(Schedule({0}, {1}), std::invalid_argument);
  CHECK_THROWS_AS(Schedule({}, {}), std::invalid_argument);
  // lcm of the first primes overflows the period limit long before 64 bits.
  CHECK_THROWS_WITH_AS(Schedule({2, 2, 2, 2, 2, 2, 2, 2, 2, 2}, {2, 3, 5, 7, 11, 13, 17, 19, 23, 29}),
                       doctest::Contains("period"), std::invalid_argument);
  CHECK_THROWS_WITH_AS(Schedule(std::vector<std::uint32_t>(40, 2), std::vector<std::uint32_t>(40, 1)),
                       doctest::Contains("joint action"), std::invalid_argument);
}
