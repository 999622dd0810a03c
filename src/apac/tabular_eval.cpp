#include <cmath>
#include <stdexcept>

#include "apsolve/apac/agent.hpp"
#include "apsolve/apac/persistence.hpp"
#include "apsolve/apac/tabular_env.hpp"
#include "apsolve/apac/train.hpp"

namespace apsolve::apac {

double exact_greedy_objective(Agent& agent, const TabularEnv& env, double tolerance) {
  const auto& layout = agent.layout();
  if (layout.algorithm == Algorithm::sac_l)
    throw std::invalid_argument("exact_greedy_objective: SAC-L's input is not a function of (t, s, abar)");
  const Model& m = env.model();
  const auto& space = env.action_space();
  const std::uint32_t S = m.num_states(), A = m.num_actions(), L = space.period(),
                      W = space.width();
  // The greedy joint action at every (t, s, abar), and the applied Gamma_{t,abar}(.) of it.
  std::vector<std::uint32_t> applied(std::size_t{L} * S * A);
  // The inputs come from the trainer's FeatureBuilder, reset to abar: for SAC-L-compact the
  // last applied action is abar, for the others the features are the observation.
  FeatureBuilder fb(layout, space, S);
  std::vector<float> obs(S), feat(fb.size()), prev(W), proposal(W), out(W);
  std::vector<std::uint32_t> digits(space.num_factors());
  for (std::uint32_t t = 0; t < L; ++t)
    for (std::uint32_t s = 0; s < S; ++s)
      for (std::uint32_t abar = 0; abar < A; ++abar) {
        std::fill(obs.begin(), obs.end(), 0.0f);
        obs[s] = 1.0f;
        std::fill(prev.begin(), prev.end(), 0.0f);
        m.schedule.decode(abar, digits);
        for (std::uint32_t k = 0; k < space.num_factors(); ++k) prev[space.offset(k) + digits[k]] = 1.0f;
        fb.reset(prev);
        fb.build(obs, t, feat);
        agent.act(feat, prev, t, true, proposal);
        project_action(space, t, prev, proposal, out);
        applied[(std::size_t{t} * S + s) * A + abar] = env.joint_action(out);
      }
  // V(t, s, abar) = R(s, a) + gamma sum_s' P(s'|s,a) V(t+1, s', a), a = applied(t, s, abar).
  const double g = m.discount;
  const auto& P = m.transitions;
  std::vector<double> v(applied.size(), 0.0), next(applied.size());
  for (int iter = 0; iter < 1000000; ++iter) {
    double diff = 0.0;
    for (std::uint32_t t = 0; t < L; ++t)
      for (std::uint32_t s = 0; s < S; ++s)
        for (std::uint32_t abar = 0; abar < A; ++abar) {
          const auto i = (std::size_t{t} * S + s) * A + abar;
          const auto a = applied[i];
          const auto row = m.row(s, a);
          double q = m.reward[row];
          const std::size_t base = std::size_t{(t + 1) % L} * S * A;
          for (auto e = P.row_start()[row]; e < P.row_start()[row + 1]; ++e)
            q += g * P.value()[e] * v[base + std::size_t{P.column()[e]} * A + a];
          diff = std::max(diff, std::abs(q - v[i]));
          next[i] = q;
        }
    v.swap(next);
    if (diff * g / (1.0 - g) <= tolerance) break;
  }
  double objective = 0.0;
  for (std::uint32_t s = 0; s < S; ++s)
    for (std::uint32_t abar = 0; abar < A; ++abar)
      objective += m.initial[s] * v[std::size_t{s} * A + abar] / A;
  return objective;
}

}  // namespace apsolve::apac
