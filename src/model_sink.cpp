// The in-memory sink and the replay of a Model into any sink.
#include "apsolve/model_sink.hpp"

#include <stdexcept>

namespace apsolve {

void ModelBuilder::begin(const Model& header, const ModelSize& size) {
  model_ = Model{};
  model_.name = header.name;
  model_.description = header.description;
  model_.discount = header.discount;
  model_.has_discount = header.has_discount;
  model_.labels = header.labels;
  model_.states = header.states.empty() ? index_names(size.states) : header.states;
  model_.factors = header.factors;
  model_.schedule = header.schedule;
  model_.initial = header.initial;
  model_.reward.reserve(size.pairs);
  pairs_ = size.pairs;
  builder_ = {};
  builder_.reserve(size.states, size.pairs, size.nnz);
}

void ModelBuilder::add_row(std::span<const std::uint32_t> column, std::span<const double> value,
                           double reward) {
  if (column.empty()) {  // an unavailable pair: the mask is made at the first one
    if (!model_.has_mask()) model_.available.assign(pairs_, true);
    if (model_.reward.size() >= model_.available.size()) throw std::logic_error("model builder: more rows than announced");
    model_.available[model_.reward.size()] = false;
  }
  for (std::size_t i = 0; i < column.size(); ++i) builder_.add_entry(column[i], value[i]);
  builder_.end_row();
  model_.reward.push_back(reward);
}

void ModelBuilder::end_state() { builder_.end_state(); }

void ModelBuilder::finish() { model_.transitions = builder_.finish(model_.available); }

ModelSize model_size(const Model& m) {
  ModelSize z;
  z.states = m.num_states();
  z.actions = m.num_actions();
  z.pairs = m.transitions.num_rows();
  z.nnz = m.transitions.nnz();
  z.masked = m.has_mask();
  return z;
}

void emit_model(const Model& m, ModelSink& sink) {
  sink.begin(m, model_size(m));  // a sink reads only the header's members
  const TransitionMatrix& P = m.transitions;
  for (std::uint32_t s = 0; s < m.num_states(); ++s) {
    for (std::uint64_t r = P.group_start()[s]; r < P.group_start()[s + 1]; ++r) {
      const std::uint64_t b = P.row_start()[r], n = P.row_start()[r + 1] - b;
      sink.add_row({P.column().data() + b, n}, {P.value().data() + b, n}, m.reward[r]);
    }
    sink.end_state();
  }
  sink.finish();
}

}  // namespace apsolve
