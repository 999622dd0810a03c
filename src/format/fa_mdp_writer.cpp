// fa-mdp/1 writer: one rule per (state, action) pair, so that reading the file back
// reproduces every array of the model exactly (nlohmann prints doubles in the shortest form
// that parses back to the same bits).
#include <vector>

#include "apsolve/format.hpp"
#include "binary_container.hpp"

namespace apsolve {

using nlohmann::json;

json model_to_json(const Model& model) {
  json doc = json::object();
  doc["format"] = "fa-mdp/1";
  if (!model.name.empty()) doc["name"] = model.name;
  if (!model.description.empty()) doc["description"] = model.description;
  doc["discount"] = model.discount;
  doc["states"] = model.states;

  json factors = json::array();
  for (const Factor& f : model.factors)
    factors.push_back({{"name", f.name}, {"values", f.values}, {"persistence", f.persistence}});
  doc["factors"] = std::move(factors);

  json initial = json::object();
  for (std::uint32_t s = 0; s < model.num_states(); ++s)
    if (model.initial[s] != 0.0) initial[model.states[s]] = model.initial[s];
  doc["initial"] = std::move(initial);

  const TransitionMatrix& P = model.transitions;
  const std::uint32_t A = model.num_actions();
  std::vector<std::uint32_t> digits(model.schedule.num_factors());
  json rules = json::array();
  rules.get_ref<json::array_t&>().reserve(P.num_rows());
  for (std::uint32_t s = 0; s < model.num_states(); ++s) {
    for (std::uint32_t a = 0; a < A; ++a) {
      const std::uint64_t r = model.row(s, a);
      model.schedule.decode(a, digits);
      // Zero-probability entries are kept: they are part of the CSR the reader rebuilds.
      json next = json::object();
      for (std::uint64_t j = P.row_start[r]; j < P.row_start[r + 1]; ++j)
        next[model.states[P.column[j]]] = P.value[j];
      rules.push_back({{"state", model.states[s]},
                       {"action", digits},
                       {"next", std::move(next)},
                       {"reward", model.reward[r]}});
    }
  }
  doc["transitions"] = std::move(rules);
  return doc;
}

void write_model(const Model& model, const std::filesystem::path& path) {
  if (encoding_for(path) == Encoding::binary) return write_binary_model(model, path);
  write_document(model_to_json(model), path);
}

}  // namespace apsolve
