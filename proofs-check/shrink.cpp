// Shrinking the failing model itself (after the recipe has been made as small as it goes):
// each step edits the Model's arrays and keeps the edit only when the property still fails.
// The model keeps the failing case's draw seed, so the property makes the same random draws.
#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "models.hpp"

namespace proofs {

namespace {

using Row = std::vector<std::pair<std::uint32_t, double>>;

std::vector<Row> rows_of(const apsolve::Model& m) {
  const auto& P = m.transitions;
  std::vector<Row> rows(P.num_rows());
  for (std::uint64_t r = 0; r < P.num_rows(); ++r)
    for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j) rows[r].push_back({P.column()[j], P.value()[j]});
  return rows;
}

// Rows (|S| |A| of them, state-major) back into the CSR; duplicates are merged, order sorted.
void set_rows(apsolve::Model& m, std::vector<Row> rows) {
  apsolve::TransitionBuilder b;
  const std::uint32_t A = m.num_actions();
  for (std::uint64_t r = 0; r < rows.size(); ++r) {
    Row& row = rows[r];
    std::sort(row.begin(), row.end());
    Row merged;
    for (const auto& e : row)
      if (!merged.empty() && merged.back().first == e.first) merged.back().second += e.second;
      else merged.push_back(e);
    for (const auto& [c, p] : merged) b.add_entry(c, p);
    b.end_row();
    if ((r + 1) % A == 0) b.end_state();
  }
  m.transitions = b.finish();
}

// The model without state k: transitions into k go to state k == 0 ? 1 : 0 instead.
apsolve::Model drop_state(const apsolve::Model& m, std::uint32_t k) {
  apsolve::Model out = m;
  const std::uint32_t S = m.num_states(), A = m.num_actions(), to = k == 0 ? 1 : 0;
  auto rows = rows_of(m);
  std::vector<Row> kept;
  out.reward.clear();
  for (std::uint32_t s = 0; s < S; ++s) {
    if (s == k) continue;
    for (std::uint32_t a = 0; a < A; ++a) {
      Row row;
      for (auto [c, p] : rows[std::uint64_t{s} * A + a]) {
        if (c == k) c = to;
        row.push_back({c > k ? c - 1 : c, p});
      }
      kept.push_back(std::move(row));
      out.reward.push_back(m.reward[std::uint64_t{s} * A + a]);
    }
  }
  out.states.erase(out.states.begin() + k);
  out.initial.erase(out.initial.begin() + k);
  double total = 0.0;
  for (double p : out.initial) total += p;
  if (total <= 0) out.initial.assign(S - 1, 0.0), out.initial[0] = 1.0;
  else for (double& p : out.initial) p /= total;
  set_rows(out, std::move(kept));
  return out;
}

// The model with factor k fixed at its value 0 (the factor disappears).
apsolve::Model drop_factor(const apsolve::Model& m, std::uint32_t k) {
  apsolve::Model out = m;
  const auto& sc = m.schedule;
  const std::uint32_t S = m.num_states(), A = m.num_actions();
  auto rows = rows_of(m);
  std::vector<Row> kept;
  out.reward.clear();
  for (std::uint32_t s = 0; s < S; ++s)
    for (std::uint32_t a = 0; a < A; ++a)
      if (sc.digit(a, k) == 0) kept.push_back(rows[std::uint64_t{s} * A + a]), out.reward.push_back(m.reward[std::uint64_t{s} * A + a]);
  out.factors.erase(out.factors.begin() + k);
  out.rebuild_schedule();
  set_rows(out, std::move(kept));
  return out;
}

double round_to(double x, double step) { return std::round(x / step) * step; }

}  // namespace

ModelCase shrink_model(const ModelCase& failing, const std::function<bool(const ModelCase&)>& violates,
                       std::uint64_t draw_seed, std::uint32_t& tries) {
  ModelCase best = failing;
  best.recipe.reset();
  best.draw_seed = draw_seed;
  if (best.label.rfind("model-shrunk ", 0) != 0) best.label = "model-shrunk " + best.label;
  auto attempt = [&](apsolve::Model m) {
    ++tries;
    try {
      m.check_consistency();
    } catch (const std::exception&) {
      return false;
    }
    ModelCase c = best;
    c.model = std::move(m);
    if (!violates(c)) return false;
    best = std::move(c);
    return true;
  };
  // Drop states, then factors, one at a time while some drop still fails.
  for (bool again = true; again && best.model.num_states() > 1;) {
    again = false;
    for (std::uint32_t k = 0; k < best.model.num_states() && !again; ++k) again = attempt(drop_state(best.model, k));
  }
  for (bool again = true; again && best.model.factors.size() > 1;) {
    again = false;
    for (std::uint32_t k = 0; k < best.model.factors.size() && !again; ++k) again = attempt(drop_factor(best.model, k));
  }
  // Smaller discount and persistences.
  for (double g : {0.0, 0.5, 0.9})
    if (g < best.model.discount) {
      apsolve::Model m = best.model;
      m.discount = g;
      if (attempt(std::move(m))) break;
    }
  for (std::uint32_t k = 0; k < best.model.factors.size(); ++k)
    while (best.model.factors[k].persistence > 1) {
      apsolve::Model m = best.model;
      --m.factors[k].persistence;
      m.rebuild_schedule();
      if (!attempt(std::move(m))) break;
    }
  // Merge each row's successors into its likeliest one, all rows at once, then row by row.
  auto deterministic = [](Row& row) {
    const auto top = *std::max_element(row.begin(), row.end(), [](auto& a, auto& b) { return a.second < b.second; });
    row.assign(1, {top.first, 1.0});
  };
  {
    auto rows = rows_of(best.model);
    for (Row& row : rows) deterministic(row);
    apsolve::Model m = best.model;
    set_rows(m, rows);
    if (!attempt(std::move(m)))
      for (std::uint64_t r = 0; r < best.model.transitions.num_rows(); ++r) {
        auto one = rows_of(best.model);
        if (one[r].size() < 2) continue;
        deterministic(one[r]);
        apsolve::Model mr = best.model;
        set_rows(mr, one);
        attempt(std::move(mr));
      }
  }
  // Round probabilities to quarters (the last entry takes the remainder) and rewards to
  // integers, then to tenths.
  {
    auto rows = rows_of(best.model);
    for (Row& row : rows) {
      double used = 0.0;
      for (std::size_t j = 0; j + 1 < row.size(); ++j) used += (row[j].second = round_to(row[j].second, 0.25));
      row.back().second = 1.0 - used;
    }
    apsolve::Model m = best.model;
    set_rows(m, rows);
    attempt(std::move(m));
  }
  for (double step : {1.0, 0.1}) {
    apsolve::Model m = best.model;
    for (double& r : m.reward) r = round_to(r, step);
    if (attempt(std::move(m))) break;
  }
  return best;
}

}  // namespace proofs
