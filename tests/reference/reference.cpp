#include "reference.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include "apsolve/generators.hpp"

namespace ref {

namespace {
constexpr double kUnit = std::numeric_limits<double>::epsilon() / 2;

}  // namespace

std::vector<std::uint32_t> digits(std::uint32_t a, const std::vector<std::uint32_t>& n) {
  std::vector<std::uint32_t> d(n.size());
  for (std::size_t k = n.size(); k-- > 0;) d[k] = a % n[k], a /= n[k];
  return d;
}

std::uint32_t number(const std::vector<std::uint32_t>& d, const std::vector<std::uint32_t>& n) {
  std::uint32_t a = 0;
  for (std::size_t k = 0; k < n.size(); ++k) a = a * n[k] + d[k];
  return a;
}

std::uint32_t gamma_proj(std::uint32_t t, std::uint32_t prev, std::uint32_t proposed,
                         const std::vector<std::uint32_t>& n, const std::vector<std::uint32_t>& c) {
  const auto p = digits(prev, n);
  auto q = digits(proposed, n);
  for (std::size_t k = 0; k < n.size(); ++k)
    if (t % c[k] != 0) q[k] = p[k];
  return number(q, n);
}

std::uint64_t lcm_of(const std::vector<std::uint32_t>& c) {
  std::uint64_t L = 1;
  for (std::uint32_t x : c) L = L / std::gcd(L, std::uint64_t{x}) * x;
  return L;
}

double row_dot(const apsolve::Model& m, std::uint64_t row, std::span<const double> v,
               std::size_t stride, std::size_t offset) {
  const auto& P = m.transitions;
  double acc = 0.0;
  for (std::uint64_t j = P.row_start()[row]; j < P.row_start()[row + 1]; ++j)
    acc += P.value()[j] * v[P.column()[j] * stride + offset];
  return acc;
}

double dot_initial(const apsolve::Model& m, const std::vector<double>& v) {
  double j = 0.0;
  for (std::size_t s = 0; s < v.size(); ++s) j += m.initial[s] * v[s];
  return j;
}

Digits::Digits(const apsolve::Model& m) {
  for (const auto& f : m.factors) {
    n.push_back(static_cast<std::uint32_t>(f.values.size()));
    c.push_back(f.persistence);
  }
  for (std::uint32_t x : n) A *= x;
  const std::uint64_t period = lcm_of(c);
  if (period > (1u << 20)) throw std::invalid_argument("reference: period too large");
  L = static_cast<std::uint32_t>(period);
  available = m.available;
}

bool Digits::keeps(std::uint32_t t, std::uint32_t s, std::uint32_t prev) const {
  for (std::uint32_t q = 0; q < A; ++q)
    if (is_available(s, project(t, prev, q))) return true;
  return false;
}

std::vector<std::uint32_t> Digits::split(std::uint32_t a) const { return digits(a, n); }

std::uint32_t Digits::join(const std::vector<std::uint32_t>& d) const { return number(d, n); }

std::uint32_t Digits::project(std::uint32_t t, std::uint32_t prev, std::uint32_t proposed) const {
  return gamma_proj(t, prev, proposed, n, c);
}

std::uint32_t Digits::fixed_count(std::uint32_t t) const {
  std::uint32_t x = 1;
  for (std::size_t k = 0; k < n.size(); ++k)
    if (!is_free(k, t)) x *= n[k];
  return x;
}

std::uint32_t Digits::free_count(std::uint32_t t) const { return A / fixed_count(t); }

std::uint32_t Digits::fixed_index(std::uint32_t t, std::uint32_t a) const {
  const auto d = split(a);
  std::uint32_t x = 0;
  for (std::size_t k = 0; k < n.size(); ++k)
    if (!is_free(k, t)) x = x * n[k] + d[k];
  return x;
}

std::uint32_t Digits::free_index(std::uint32_t t, std::uint32_t a) const {
  const auto d = split(a);
  std::uint32_t f = 0;
  for (std::size_t k = 0; k < n.size(); ++k)
    if (is_free(k, t)) f = f * n[k] + d[k];
  return f;
}

std::uint32_t Digits::compose(std::uint32_t t, std::uint32_t x, std::uint32_t f) const {
  std::vector<std::uint32_t> d(n.size());
  for (std::size_t k = n.size(); k-- > 0;) {  // least significant first, separately per part
    if (is_free(k, t)) d[k] = f % n[k], f /= n[k];
    else d[k] = x % n[k], x /= n[k];
  }
  return join(d);
}

namespace {
template <class FreePart>
apsolve::PeriodicPolicy build_policy(const apsolve::Model& m, const Digits& d, FreePart&& free_part) {
  apsolve::PeriodicPolicy pi;
  pi.actions.resize(d.L);
  for (std::uint32_t t = 0; t < d.L; ++t) {
    const std::uint32_t X = d.fixed_count(t);
    pi.actions[t].resize(std::uint64_t{m.num_states()} * X);
    for (std::uint64_t i = 0; i < pi.actions[t].size(); ++i)
      pi.actions[t][i] = d.compose(t, static_cast<std::uint32_t>(i % X),
                                   free_part(t, static_cast<std::uint32_t>(i / X)));
  }
  return pi;
}
}  // namespace

apsolve::PeriodicPolicy initial_policy(const apsolve::Model& m, const Digits& d) {
  return build_policy(m, d, [](std::uint32_t, std::uint32_t) { return 0u; });
}

apsolve::PeriodicPolicy stationary_policy(const apsolve::Model& m, const Digits& d,
                                          const std::vector<std::uint32_t>& actions) {
  return build_policy(m, d, [&](std::uint32_t t, std::uint32_t s) { return d.free_index(t, actions[s]); });
}

apsolve::PeriodicPolicy random_policy(const apsolve::Model& m, const Digits& d,
                                      std::mt19937_64& rng) {
  return build_policy(m, d, [&](std::uint32_t t, std::uint32_t) {
    return static_cast<std::uint32_t>(apsolve::uniform_below(rng, d.free_count(t)));
  });
}

std::uint32_t proposal(const apsolve::PeriodicPolicy& pi, const Digits& d, std::uint32_t t,
                       std::uint32_t s, std::uint32_t prev) {
  const std::uint32_t phase = t % d.L;
  return pi.actions[phase][std::uint64_t{s} * d.fixed_count(phase) + d.fixed_index(phase, prev)];
}

Rule deterministic_rule(const apsolve::PeriodicPolicy& pi, const Digits& d) {
  return [&pi, &d](std::uint32_t t, std::uint32_t s, std::uint32_t prev, Executed& out) {
    out.assign(1, {d.executed(t, s, prev, proposal(pi, d, t, s, prev)), 1.0});
  };
}

std::optional<ChainValues> chain_values(const apsolve::Model& m, const Digits& d,
                                        std::uint32_t period, const Rule& rule,
                                        std::uint64_t max_unknowns) {
  const std::uint32_t S = m.num_states(), A = d.A;
  const std::uint64_t block = std::uint64_t{S} * A, n = period * block;
  if (n > max_unknowns || block > 600) return std::nullopt;
  const auto& P = m.transitions;
  const double g = m.discount;
  const auto nb = static_cast<Eigen::Index>(block);
  // V_t = r_t + B_t V_{t+1} (t mod period) with B_t = gamma * (transitions of the chain).
  // Dense blocks for the solve, sparse rows of I - gamma P_chain for the residual.
  std::vector<Eigen::MatrixXd> B(period, Eigen::MatrixXd::Zero(nb, nb));
  std::vector<std::vector<std::pair<std::uint64_t, double>>> rows(n);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
  Executed ex;
  for (std::uint32_t t = 0; t < period; ++t)
    for (std::uint32_t s = 0; s < S; ++s)
      for (std::uint32_t prev = 0; prev < A; ++prev) {
        const std::uint64_t local = std::uint64_t{s} * A + prev, i = t * block + local;
        const std::uint64_t next = ((t + 1) % period) * block;
        rule(t, s, prev, ex);
        rows[i].push_back({i, 1.0});
        for (const auto& [a, p] : ex) {
          if (p == 0.0) continue;
          const std::uint64_t r = std::uint64_t{s} * A + a;
          b[static_cast<Eigen::Index>(i)] += p * m.reward[r];
          for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j) {
            const std::uint64_t col = std::uint64_t{P.column()[j]} * A + a;
            B[t](static_cast<Eigen::Index>(local), static_cast<Eigen::Index>(col)) += g * p * P.value()[j];
            rows[i].push_back({next + col, -g * p * P.value()[j]});
          }
        }
      }
  // Cyclic reduction to phase 0: V_0 = c + G V_0 with G = B_0 ... B_{M-1}, ||G|| <= gamma^M,
  // so I - G is well conditioned; then V_t = r_t + B_t V_{t+1} backwards.
  Eigen::MatrixXd G = Eigen::MatrixXd::Identity(nb, nb);
  for (std::uint32_t t = period; t-- > 0;) G = B[t] * G;
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(Eigen::MatrixXd::Identity(nb, nb) - G);
  auto solve = [&](const Eigen::VectorXd& rhs) {
    auto part = [&](std::uint32_t t) { return rhs.segment(static_cast<Eigen::Index>(t * block), nb); };
    Eigen::VectorXd c = Eigen::VectorXd::Zero(nb);
    for (std::uint32_t t = period; t-- > 0;) c = part(t) + B[t] * c;
    Eigen::VectorXd x(static_cast<Eigen::Index>(n));
    Eigen::VectorXd v = lu.solve(c);
    x.segment(0, nb) = v;
    for (std::uint32_t t = period; t-- > 1;) {
      v = part(t) + B[t] * v;
      x.segment(static_cast<Eigen::Index>(t * block), nb) = v;
    }
    return x;
  };
  Eigen::VectorXd x = solve(b);
  Eigen::VectorXd r(static_cast<Eigen::Index>(n));
  double bound = 0.0;
  // Residual in long double plus a bound on its own rounding; one refinement step first.
  auto residual = [&] {
    bound = 0.0;
    for (std::uint64_t i = 0; i < n; ++i) {
      long double acc = b[static_cast<Eigen::Index>(i)], mag = std::abs(acc);
      for (const auto& [j, v] : rows[i]) {
        const long double term = static_cast<long double>(v) * x[static_cast<Eigen::Index>(j)];
        acc -= term;
        mag += std::abs(term);
      }
      r[static_cast<Eigen::Index>(i)] = static_cast<double>(acc);
      const long double err = std::abs(acc) + (rows[i].size() + 2) *
                                                  std::numeric_limits<long double>::epsilon() * mag;
      bound = std::max(bound, static_cast<double>(err));
    }
  };
  residual();
  x += solve(r);
  residual();
  ChainValues out;
  out.period = period, out.S = S, out.A = A;
  out.v.assign(x.data(), x.data() + n);
  out.error = bound / (1.0 - g) * (1.0 + 1e-9);
  if (!std::isfinite(out.error)) out.error = INFINITY;
  return out;
}

FiniteMemoryPolicy embed(const apsolve::PeriodicPolicy& pi, const Digits& d, std::uint32_t S,
                         std::uint32_t period) {
  FiniteMemoryPolicy p;
  p.period = period, p.S = S, p.A = d.A;
  p.proposal.resize(std::uint64_t{period} * S * d.A);
  for (std::uint32_t t = 0; t < period; ++t)
    for (std::uint32_t s = 0; s < S; ++s)
      for (std::uint32_t prev = 0; prev < d.A; ++prev) p.at(t, s, prev) = proposal(pi, d, t, s, prev);
  return p;
}

Rule finite_memory_rule(const FiniteMemoryPolicy& p, const Digits& d) {
  return [&p, &d](std::uint32_t t, std::uint32_t s, std::uint32_t prev, Executed& out) {
    out.assign(1, {d.executed(t, s, prev, p.at(t, s, prev)), 1.0});
  };
}

std::optional<FiniteMemoryIteration> finite_memory_iteration(const apsolve::Model& m, const Digits& d,
                                                             FiniteMemoryPolicy start,
                                                             std::uint32_t max_iterations) {
  FiniteMemoryIteration it;
  it.policy = std::move(start);
  FiniteMemoryPolicy& p = it.policy;
  const std::uint32_t M = p.period, S = m.num_states(), A = d.A;
  const double g = m.discount;
  while (true) {
    auto v = chain_values(m, d, M, finite_memory_rule(p, d));
    if (!v) return std::nullopt;
    it.values = std::move(*v);
    if (it.iterations == max_iterations) return it;
    ++it.iterations;
    double scale = 0.0;
    for (double x : it.values.v) scale = std::max(scale, std::abs(x));
    const double tie = 2.0 * it.values.error + 1e-12 * (1.0 + scale);
    std::uint64_t changed = 0;
    for (std::uint32_t t = 0; t < M; ++t)
      for (std::uint32_t s = 0; s < S; ++s)
        for (std::uint32_t prev = 0; prev < A; ++prev) {
          // One-step lookahead on the chain: R(s, a) + gamma sum_j P(s'|s, a) V(t+1, s', a).
          auto value = [&](std::uint32_t q) {
            const std::uint32_t a = d.project(t, prev, q);
            const std::uint64_t r = std::uint64_t{s} * A + a;
            const std::size_t next = ((t + 1) % M) * std::size_t{S} * A;
            return m.reward[r] + g * row_dot(m, r, it.values.v, A, next + a);
          };
          std::uint32_t& cur = p.at(t, s, prev);
          double best = value(cur);
          const double incumbent = best;
          std::uint32_t arg = cur;
          for (std::uint32_t q = 0; q < A; ++q)
            if (const double x = value(q); x > best) best = x, arg = q;
          if (best > incumbent + tie) cur = arg, ++changed;
        }
    if (changed == 0) {
      it.stable = true;
      return it;
    }
  }
}

Optimum augmented_optimum(const apsolve::Model& m, const Digits& d) {
  const std::uint32_t L = d.L, S = m.num_states(), A = d.A;
  const auto& P = m.transitions;
  const double g = m.discount, gL = std::pow(g, L);
  std::vector<std::vector<std::uint32_t>> proj(L, std::vector<std::uint32_t>(std::size_t{A} * A));
  for (std::uint32_t t = 0; t < L; ++t)
    for (std::uint32_t p = 0; p < A; ++p)
      for (std::uint32_t q = 0; q < A; ++q) proj[t][p * A + q] = d.project(t, p, q);
  Optimum o;
  o.S = S, o.A = A;
  o.V.assign(L, std::vector<double>(std::size_t{S} * A, 0.0));
  double max_r = 0.0;
  for (double r : m.reward) max_r = std::max(max_r, std::abs(r));
  const double rows = double(m.transitions.max_row_length() + A + 3);
  std::vector<double> Q(std::size_t{S} * A), old0, next;
  for (o.cycles = 1; o.cycles <= 1'000'000; ++o.cycles) {
    old0 = o.V[0];
    for (std::uint32_t t = L; t-- > 0;) {
      next = o.V[(t + 1) % L];
      for (std::uint32_t s = 0; s < S; ++s)
        for (std::uint32_t a = 0; a < A; ++a) {
          const std::uint64_t r = std::uint64_t{s} * A + a;
          double acc = 0.0;
          for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j)
            acc += P.value()[j] * next[std::uint64_t{P.column()[j]} * A + a];
          Q[r] = m.reward[r] + g * acc;
        }
      for (std::uint32_t s = 0; s < S; ++s)
        for (std::uint32_t p = 0; p < A; ++p) {
          double best = -INFINITY;
          for (std::uint32_t q = 0; q < A; ++q)
            if (d.is_available(s, proj[t][p * A + q])) best = std::max(best, Q[s * A + proj[t][p * A + q]]);
          if (best == -INFINITY)  // no available completion of p: the hold is released
            for (std::uint32_t a = 0; a < A; ++a)
              if (d.is_available(s, a)) best = std::max(best, Q[s * A + a]);
          o.V[t][s * A + p] = best;
        }
    }
    double delta = 0.0, scale = 0.0;
    for (std::size_t i = 0; i < old0.size(); ++i) delta = std::max(delta, std::abs(o.V[0][i] - old0[i]));
    for (const auto& v : o.V)
      for (double x : v) scale = std::max(scale, std::abs(x));
    // Same kind of rounding allowance as the library documents: per cycle (row + A + 3) u
    // relative to the magnitudes, accumulated over the contraction.
    const double rho = L * rows * kUnit * (max_r + scale) / (1.0 - gL);
    o.bound0 = gL * delta / (1.0 - gL) + rho;
    o.bound = delta / (1.0 - gL) + rho;
    if (delta / (1.0 - gL) <= std::max(1e-13 * (1.0 + scale), rho)) break;
  }
  return o;
}

std::vector<double> augmented_optimum(const apsolve::Model& m) {
  const Digits d(m);
  const Optimum o = augmented_optimum(m, d);
  std::vector<double> v(m.num_states());
  for (std::uint32_t s = 0; s < v.size(); ++s) v[s] = o.at(0, s, 0);
  return v;
}

std::optional<OpenLoop> open_loop_optimum(const apsolve::Model& m, const Digits& d,
                                          std::uint64_t max_macros) {
  const std::uint32_t S = m.num_states(), A = d.A, L = d.L;
  const auto& P = m.transitions;
  const double g = m.discount, gL = std::pow(g, L);
  // The sequences, depth first: at step t every distinct Gamma_t(a_{t-1}, q) over proposals q.
  std::vector<std::vector<std::uint32_t>> seqs;
  std::vector<std::uint32_t> seq(L);
  std::function<bool(std::uint32_t)> grow = [&](std::uint32_t t) {
    if (t == L) {
      seqs.push_back(seq);
      return seqs.size() <= max_macros;
    }
    std::vector<char> seen(A, 0);
    for (std::uint32_t q = 0; q < A; ++q) {
      const std::uint32_t a = t == 0 ? q : d.project(t, seq[t - 1], q);
      if (seen[a]) continue;
      seen[a] = 1;
      seq[t] = a;
      if (!grow(t + 1)) return false;
    }
    return true;
  };
  if (!grow(0)) return std::nullopt;
  const std::size_t M = seqs.size();
  // reward[s * M + k], dist[(s * M + k) * S + s'].
  std::vector<double> reward(std::size_t{S} * M, 0.0), dist(std::size_t{S} * M * S, 0.0);
  std::vector<double> p(S), q(S);
  for (std::uint32_t s = 0; s < S; ++s)
    for (std::size_t k = 0; k < M; ++k) {
      std::fill(p.begin(), p.end(), 0.0);
      p[s] = 1.0;
      double disc = 1.0, r = 0.0;
      for (std::uint32_t t = 0; t < L; ++t) {
        std::fill(q.begin(), q.end(), 0.0);
        for (std::uint32_t u = 0; u < S; ++u) {
          if (p[u] == 0.0) continue;
          const std::uint64_t row = std::uint64_t{u} * A + seqs[k][t];
          r += disc * p[u] * m.reward[row];
          for (std::uint64_t j = P.row_start()[row]; j < P.row_start()[row + 1]; ++j) q[P.column()[j]] += p[u] * P.value()[j];
        }
        std::swap(p, q);
        disc *= g;
      }
      reward[s * M + k] = r;
      std::copy(p.begin(), p.end(), dist.begin() + static_cast<std::ptrdiff_t>((s * M + k) * S));
    }
  auto backup = [&](std::uint32_t s, std::size_t k, const std::vector<double>& v) {
    double acc = 0.0;
    for (std::uint32_t u = 0; u < S; ++u) acc += dist[(s * M + k) * S + u] * v[u];
    return reward[s * M + k] + gL * acc;
  };
  OpenLoop out;
  out.macro_actions = M;
  std::vector<std::size_t> choice(S, 0);
  std::vector<double> v(S, 0.0);
  const auto n = static_cast<Eigen::Index>(S);
  for (out.iterations = 1; out.iterations <= 1000; ++out.iterations) {
    Eigen::MatrixXd I_P = Eigen::MatrixXd::Identity(n, n);
    Eigen::VectorXd rhs(n);
    for (std::uint32_t s = 0; s < S; ++s) {
      rhs[s] = reward[s * M + choice[s]];
      for (std::uint32_t u = 0; u < S; ++u) I_P(s, u) -= gL * dist[(s * M + choice[s]) * S + u];
    }
    const Eigen::VectorXd x = I_P.partialPivLu().solve(rhs);
    v.assign(x.data(), x.data() + S);
    bool changed = false;
    for (std::uint32_t s = 0; s < S; ++s) {
      const double incumbent = backup(s, choice[s], v);
      double best = incumbent;
      std::size_t arg = choice[s];
      for (std::size_t k = 0; k < M; ++k)
        if (const double y = backup(s, k, v); y > best) best = y, arg = k;
      if (best > incumbent + 1e-13 * (1.0 + std::abs(best))) choice[s] = arg, changed = true;
    }
    if (!changed) break;
  }
  double residual = 0.0, max_r = 0.0, scale = 0.0;
  for (double r : reward) max_r = std::max(max_r, std::abs(r));
  for (std::uint32_t s = 0; s < S; ++s) {
    double best = -INFINITY;
    for (std::size_t k = 0; k < M; ++k) best = std::max(best, backup(s, k, v));
    residual = std::max(residual, std::abs(best - v[s]));
    scale = std::max(scale, std::abs(v[s]));
  }
  out.values = v;
  out.bound = (residual + double(S + L + 3) * kUnit * (max_r + scale)) / (1.0 - gL);
  out.objective = dot_initial(m, v);
  return out;
}

double trajectory_expectation(const apsolve::Model& m, const Digits& d,
                              const apsolve::PeriodicPolicy& pi, std::uint32_t t, std::uint32_t s,
                              std::uint32_t a, std::uint32_t k, const std::vector<double>& Q) {
  const auto& P = m.transitions;
  const double g = m.discount;
  const std::uint32_t A = d.A;
  double total = 0.0;
  // One path at a time: its probability, its discounted reward so far, the discount at depth.
  std::function<void(std::uint32_t, std::uint32_t, std::uint32_t, double, double, double, std::uint32_t)> walk =
      [&](std::uint32_t tau, std::uint32_t st, std::uint32_t act, double prob, double ret, double disc,
          std::uint32_t depth) {
        const std::uint64_t r = std::uint64_t{st} * A + act;
        ret += disc * m.reward[r];
        for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j) {
          const std::uint32_t s1 = P.column()[j];
          const std::uint32_t a1 = d.project(tau + 1, act, proposal(pi, d, tau + 1, s1, act));
          if (depth + 1 == k) total += prob * P.value()[j] * (ret + disc * g * Q[std::uint64_t{s1} * A + a1]);
          else walk(tau + 1, s1, a1, prob * P.value()[j], ret, disc * g, depth + 1);
        }
      };
  walk(t, s, a, 1.0, 0.0, 1.0, 0);
  return total;
}

}  // namespace ref
