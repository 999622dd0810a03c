#include "apsolve/mpi/partition.hpp"

#include "apsolve/errors.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/cuthill_mckee_ordering.hpp>

namespace apsolve::mpi {

namespace {
// The labels of `model` restricted to the new states first .. first+count-1, numbered from 0
// (new_of: the new number of each old state; empty: the same). Every label stays, empty or
// not, so that a property names the same labels on every rank.
std::vector<Label> slice_labels(const Model& model, std::uint32_t first, std::uint32_t count,
                                const std::vector<std::uint32_t>& new_of) {
  std::vector<Label> out;
  for (const Label& l : model.labels) {
    Label k{l.name, {}};
    for (const std::uint32_t s : l.states) {
      const std::uint32_t n = new_of.empty() ? s : new_of[s];
      if (n >= first && n - first < count) k.states.push_back(n - first);
    }
    std::sort(k.states.begin(), k.states.end());
    out.push_back(std::move(k));
  }
  return out;
}

// The slice of `rows` (global successor numbering), with the header fields of `model`: the
// ghosts are the successors outside the range, and columns are renumbered in place.
RowSlice make_slice(const Model& model, ModelRows rows, std::vector<std::string> names,
                    const std::vector<std::uint32_t>& new_of = {}) {
  RowSlice sl;
  const std::uint32_t first = rows.first, count = rows.count;
  sl.first = first, sl.count = count;
  Model& m = sl.local;
  m.name = model.name, m.description = model.description, m.discount = model.discount;
  m.has_discount = model.has_discount;
  m.labels = slice_labels(model, first, count, new_of);
  m.factors = model.factors, m.schedule = model.schedule;
  m.states = std::move(names);
  m.reward = std::move(rows.reward);
  m.initial = std::move(rows.initial);
  m.available = std::move(rows.available);  // whole states: local row s * |A| + a is global (first + s, a)
  // The columns renumbered in place; the renumbering is one to one, so rows stay valid.
  TransitionMatrix::Arrays arrays = std::move(rows.transitions).release();
  std::vector<std::uint32_t>& column = arrays.column;
  for (const std::uint32_t c : column)
    if (c < first || c >= first + count) sl.ghosts.push_back(c);
  sl.ghost_entries = sl.ghosts.size();
  std::sort(sl.ghosts.begin(), sl.ghosts.end());
  sl.ghosts.erase(std::unique(sl.ghosts.begin(), sl.ghosts.end()), sl.ghosts.end());
  for (std::uint32_t& c : column)
    c = c >= first && c < first + count
        ? c - first
        : count + static_cast<std::uint32_t>(std::lower_bound(sl.ghosts.begin(), sl.ghosts.end(), c) - sl.ghosts.begin());
  m.transitions = TransitionMatrix::from_checked_arrays(std::move(arrays));
  return sl;
}
}  // namespace

RowSlice slice_rows(const Model& model, std::uint32_t first, std::uint32_t count) {
  if (std::uint64_t{first} + count > model.num_states())
    throw std::invalid_argument("slice_rows: the range exceeds the model's states");
  const TransitionMatrix& P = model.transitions;
  const std::uint64_t r0 = P.group_start()[first], r1 = P.group_start()[first + count];
  const std::uint64_t j0 = P.row_start()[r0], j1 = P.row_start()[r1];
  ModelRows rows;
  rows.first = first, rows.count = count;
  TransitionMatrix::Arrays L;  // a copy of checked rows
  L.group_start.resize(count + 1);
  for (std::uint32_t s = 0; s <= count; ++s) L.group_start[s] = P.group_start()[first + s] - r0;
  L.row_start.resize(r1 - r0 + 1);
  for (std::uint64_t r = r0; r <= r1; ++r) L.row_start[r - r0] = P.row_start()[r] - j0;
  L.column.assign(P.column().begin() + j0, P.column().begin() + j1);
  L.value.assign(P.value().begin() + j0, P.value().begin() + j1);
  rows.transitions = TransitionMatrix::from_checked_arrays(std::move(L));
  rows.reward.assign(model.reward.begin() + r0, model.reward.begin() + r1);
  rows.initial.assign(model.initial.begin() + first, model.initial.begin() + first + count);
  if (model.has_mask()) rows.available.assign(model.available.begin() + r0, model.available.begin() + r1);
  return make_slice(model, std::move(rows), {model.states.begin() + first, model.states.begin() + first + count});
}

RowSlice read_slice(BinaryModelFile& file, std::uint32_t first, std::uint32_t count) {
  const Model& h = file.header();
  return make_slice(h, file.read_rows(first, count), {h.states.begin() + first, h.states.begin() + first + count});
}

RowSlice read_slice(BinaryModelFile& file, const std::vector<std::uint32_t>& order, std::uint32_t first,
                    std::uint32_t count) {
  const Model& h = file.header();
  const std::uint32_t S = h.num_states();
  if (order.size() != S || std::uint64_t{first} + count > S)
    throw std::invalid_argument("read_slice: the order or the range does not fit the model");
  std::vector<std::uint32_t> new_of(S, S);
  for (std::uint32_t i = 0; i < S; ++i) {
    if (order[i] >= S || new_of[order[i]] != S) throw std::invalid_argument("read_slice: not a permutation");
    new_of[order[i]] = i;
  }
  // New state i is old state order[i]: its rows are one range of one state, renumbered as
  // renumber_states does (entries keep their order).
  ModelRows rows;
  rows.first = first, rows.count = count;
  TransitionMatrix::Arrays T;  // checked rows, renumbered one to one
  std::vector<std::string> names;
  // Sized for the model's mean row count and 10 % more: growing by doubling would hold up to
  // three times the entries at a reallocation.
  const std::uint64_t A = h.num_actions();
  const auto expect = static_cast<std::size_t>(double(file.entries()) / double(S) * count * 1.1) + 16;
  T.column.reserve(expect), T.value.reserve(expect);
  T.row_start.reserve(count * A + 1), T.group_start.reserve(count + 1);
  rows.reward.reserve(count * A), rows.initial.reserve(count), names.reserve(count);
  for (std::uint32_t i = first; i < first + count; ++i) {
    const ModelRows one = file.read_rows(order[i], 1);
    const TransitionMatrix& P = one.transitions;
    for (std::uint64_t r = 0; r < P.num_rows(); ++r) {
      for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j) {
        T.column.push_back(new_of[P.column()[j]]);
        T.value.push_back(P.value()[j]);
      }
      T.row_start.push_back(T.column.size());
    }
    T.group_start.push_back(T.row_start.size() - 1);
    rows.reward.insert(rows.reward.end(), one.reward.begin(), one.reward.end());
    rows.available.insert(rows.available.end(), one.available.begin(), one.available.end());  // empty: no mask
    rows.initial.push_back(one.initial[0]);
    names.push_back(h.states[order[i]]);
  }
  rows.transitions = TransitionMatrix::from_checked_arrays(std::move(T));
  return make_slice(h, std::move(rows), std::move(names), new_of);
}

RowRange block_range(std::uint32_t states, std::uint32_t ranks, std::uint32_t rank) {
  const std::uint32_t base = states / ranks, extra = states % ranks;
  return {rank * base + std::min(rank, extra), base + (rank < extra ? 1u : 0u)};
}

double ghost_fraction(const Model& model, std::uint32_t ranks) {
  const TransitionMatrix& P = model.transitions;
  std::uint64_t remote = 0;
  for (std::uint32_t k = 0; k < ranks; ++k) {
    const RowRange g = block_range(model.num_states(), ranks, k);
    for (std::uint64_t j = P.row_start()[P.group_start()[g.first]],
                       je = P.row_start()[P.group_start()[g.first + g.count]]; j < je; ++j)
      remote += P.column()[j] < g.first || P.column()[j] >= g.first + g.count;
  }
  return P.nnz() ? double(remote) / double(P.nnz()) : 0.0;
}

std::vector<std::uint32_t> cuthill_mckee_order(const Model& model) {
  using Graph = boost::adjacency_list<boost::vecS, boost::vecS, boost::undirectedS,
                                      boost::property<boost::vertex_color_t, boost::default_color_type,
                                                      boost::property<boost::vertex_degree_t, int>>>;
  const std::uint32_t S = model.num_states();
  const TransitionMatrix& P = model.transitions;
  Graph g(S);
  std::vector<std::uint32_t> succ;
  for (std::uint32_t s = 0; s < S; ++s) {
    succ.assign(P.column().begin() + P.row_start()[P.group_start()[s]],
                P.column().begin() + P.row_start()[P.group_start()[s + 1]]);
    std::sort(succ.begin(), succ.end());
    succ.erase(std::unique(succ.begin(), succ.end()), succ.end());
    for (std::uint32_t c : succ)
      if (c != s) boost::add_edge(s, c, g);
  }
  std::vector<Graph::vertex_descriptor> inv(S);
  boost::cuthill_mckee_ordering(g, inv.rbegin(), boost::get(boost::vertex_color, g),
                                boost::make_degree_map(g));
  return {inv.begin(), inv.end()};
}

Model renumber_states(const Model& model, const std::vector<std::uint32_t>& order) {
  const std::uint32_t S = model.num_states();
  const std::uint64_t A = model.num_actions();
  if (order.size() != S) throw std::invalid_argument("renumber_states: the order has the wrong size");
  std::vector<std::uint32_t> new_of(S, S);
  for (std::uint32_t i = 0; i < S; ++i) {
    if (order[i] >= S || new_of[order[i]] != S) throw std::invalid_argument("renumber_states: not a permutation");
    new_of[order[i]] = i;
  }
  Model m;
  m.name = model.name, m.description = model.description, m.discount = model.discount;
  m.has_discount = model.has_discount;
  m.labels = slice_labels(model, 0, S, new_of);
  m.factors = model.factors, m.schedule = model.schedule;
  m.states.resize(S), m.initial.resize(S), m.reward.resize(model.reward.size());
  if (model.has_mask()) m.available.resize(model.available.size());
  const TransitionMatrix& P = model.transitions;
  TransitionBuilder b;
  b.reserve(S, P.num_rows(), P.nnz());
  for (std::uint32_t i = 0; i < S; ++i) {
    const std::uint32_t s = order[i];
    m.states[i] = model.states[s], m.initial[i] = model.initial[s];
    for (std::uint64_t a = 0; a < A; ++a) {
      const std::uint64_t r = std::uint64_t{s} * A + a;
      m.reward[std::uint64_t{i} * A + a] = model.reward[r];
      if (model.has_mask()) m.available[std::uint64_t{i} * A + a] = model.available[r];
      // Entries keep their order, so every row sums in the same order as before.
      for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j) b.add_entry(new_of[P.column()[j]], P.value()[j]);
      b.end_row();
    }
    b.end_state();
  }
  m.transitions = b.finish(m.available);
  return m;
}

}  // namespace apsolve::mpi
