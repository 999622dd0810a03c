// The Markov chain an L-periodic policy induces (apsolve/analysis.hpp, induced_chain): the
// reached nodes (phase t, state s, fixed part x) of reachable_states, numbered by (t, s, x),
// each with the one row of the action App. D's execution rule takes there.
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apsolve/analysis.hpp"
#include "apsolve/limits.hpp"

namespace apsolve {

Model induced_chain(const Model& model, const PeriodicPolicy& policy, std::uint64_t memory_limit) {
  const Reachability reach = reachable_states(model, policy, memory_limit);
  const Schedule& sc = model.schedule;
  const std::uint32_t L = sc.period(), S = model.num_states();
  const TransitionMatrix& P = model.transitions;
  // Node ids: offset[t] + (s * X_t + x) -> the number of the reached node, or none.
  constexpr std::uint64_t kNone = ~std::uint64_t{0};
  std::vector<std::vector<std::uint64_t>> id(L);
  std::uint64_t n = 0, nnz = 0;
  for (std::uint32_t t = 0; t < L; ++t) {
    id[t].assign(reach.node_reached[t].size(), kNone);
    for (std::uint64_t i = 0; i < id[t].size(); ++i)
      if (reach.node_reached[t][i]) {
        id[t][i] = n++;
        nnz += P.row_length(model.row(static_cast<std::uint32_t>(i / sc.fixed_count(t)), policy.actions[t][i]));
      }
  }
  if (n > 0xFFFFFFFEull) throw std::length_error(fmt::format("the induced chain has {} nodes (more than 2^32 - 2)", n));
  check_memory("the induced chain (--export-chain) beside the model",
               add_sat(model.bytes(), add_sat(mul_sat(nnz, 12), mul_sat(n, 96))), memory_limit_or_default(memory_limit));
  Model c;
  c.name = model.name + "-chain";
  c.description = fmt::format("the chain the policy induces on {} over (phase, state, held)", model.name);
  c.discount = model.discount;
  c.has_discount = model.has_discount;
  c.factors = {Factor{"policy", {"policy"}, 1}};
  c.rebuild_schedule();
  TransitionBuilder b;
  b.reserve(n, n, nnz);
  c.states.reserve(n);
  c.reward.reserve(n);
  c.initial.assign(n, 0.0);
  std::vector<std::vector<std::uint32_t>> members(model.labels.size());
  std::vector<std::vector<bool>> in_label(model.labels.size(), std::vector<bool>(S, false));
  for (std::size_t k = 0; k < model.labels.size(); ++k)
    for (std::uint32_t s : model.labels[k].states) in_label[k][s] = true;
  for (std::uint32_t t = 0; t < L; ++t) {
    const std::uint32_t X = sc.fixed_count(t), u = (t + 1) % L;
    for (std::uint64_t i = 0; i < id[t].size(); ++i) {
      if (id[t][i] == kNone) continue;
      const auto s = static_cast<std::uint32_t>(i / X), x = static_cast<std::uint32_t>(i % X);
      const std::uint32_t a = policy.actions[t][i];
      const std::uint64_t r = model.row(s, a), xn = sc.fixed_part(u, a), Xn = sc.fixed_count(u);
      for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j)  // ids rise with the target
        b.add_entry(static_cast<std::uint32_t>(id[u][std::uint64_t{P.column()[j]} * Xn + xn]), P.value()[j]);
      b.end_row();
      b.end_state();
      const auto node = static_cast<std::uint32_t>(id[t][i]);
      c.states.push_back(fmt::format("({},{},{})", t, s, x));
      c.reward.push_back(model.reward[r]);
      if (t == 0) c.initial[node] = model.initial[s];
      for (std::size_t k = 0; k < model.labels.size(); ++k)
        if (in_label[k][s]) members[k].push_back(node);
    }
  }
  c.transitions = b.finish_checked();
  for (std::size_t k = 0; k < model.labels.size(); ++k) c.labels.push_back({model.labels[k].name, std::move(members[k])});
  return c;
}

}  // namespace apsolve
