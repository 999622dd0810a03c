// The reference's own small random models: built directly from the Model's arrays, not
// through apgen or the library's generators.
#include <algorithm>
#include <random>
#include <string>

#include "reference.hpp"

namespace ref {

apsolve::Model random_model(std::uint32_t S, std::vector<std::uint32_t> sizes,
                            std::vector<std::uint32_t> persistence, std::uint32_t succ,
                            double gamma, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto u01 = [&] { return double(rng() >> 11) * 0x1.0p-53; };
  apsolve::Model m;
  m.name = "ref-random";
  m.discount = gamma;
  m.states = apsolve::index_names(S);
  for (std::size_t k = 0; k < sizes.size(); ++k)
    m.factors.push_back({"f" + std::to_string(k), apsolve::index_names(sizes[k]), persistence[k]});
  m.rebuild_schedule();
  const std::uint32_t A = m.num_actions();
  apsolve::TransitionBuilder b;
  for (std::uint32_t s = 0; s < S; ++s) {
    for (std::uint32_t a = 0; a < A; ++a) {
      std::vector<std::uint32_t> cols;
      while (cols.size() < std::min(succ, S)) {
        const auto c = static_cast<std::uint32_t>(rng() % S);
        if (std::find(cols.begin(), cols.end(), c) == cols.end()) cols.push_back(c);
      }
      std::sort(cols.begin(), cols.end());
      std::vector<double> w(cols.size());
      double tot = 0;
      for (double& x : w) tot += (x = 0.05 + u01());
      for (std::size_t j = 0; j < cols.size(); ++j) b.add_entry(cols[j], w[j] / tot);
      b.end_row();
      m.reward.push_back(2.0 * u01() - 0.5);
    }
    b.end_state();
  }
  m.transitions = b.finish();
  m.initial.assign(S, 0.0);
  m.initial[0] = 0.5;
  m.initial[S - 1] += 0.5;
  return m;
}

apsolve::Model with_random_mask(apsolve::Model m, double fraction, std::uint64_t seed, bool prefix) {
  std::mt19937_64 rng(seed);
  auto u01 = [&] { return double(rng() >> 11) * 0x1.0p-53; };
  const std::uint32_t S = m.num_states(), A = m.num_actions();
  m.available.assign(std::uint64_t{S} * A, true);
  for (std::uint32_t s = 0; s < S; ++s) {
    const auto keep = static_cast<std::uint32_t>(rng() % A);  // one pair of each state stays
    for (std::uint32_t a = 0; a < A; ++a)
      if (prefix ? a > keep && u01() < fraction : a != keep && u01() < fraction) m.available[std::uint64_t{s} * A + a] = false;
    if (prefix)  // the state's first actions, as PRISM's and Storm's choices are
      for (std::uint32_t a = 1; a < A; ++a)
        m.available[std::uint64_t{s} * A + a] = m.available[std::uint64_t{s} * A + a] && m.available[std::uint64_t{s} * A + a - 1];
  }
  const auto& P = m.transitions;
  apsolve::TransitionBuilder b;
  for (std::uint32_t s = 0; s < S; ++s) {
    for (std::uint64_t r = std::uint64_t{s} * A; r < std::uint64_t{s + 1} * A; ++r) {
      if (m.available[r])
        for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j) b.add_entry(P.column()[j], P.value()[j]);
      else
        m.reward[r] = 0.0;
      b.end_row();
    }
    b.end_state();
  }
  m.transitions = b.finish(m.available);
  return m;
}

apsolve::Model masked_random_model(const MaskedShape& shape, std::uint64_t seed) {
  apsolve::Model m = with_random_mask(random_model(shape.S, shape.n, shape.c, shape.succ, shape.g, seed), shape.fraction, seed + 1);
  m.check_consistency();
  return m;
}

}  // namespace ref
