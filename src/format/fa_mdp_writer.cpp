// fa-mdp/1 writer: one rule per (state, action) pair, so that reading the file back
// reproduces every array of the model exactly (nlohmann prints doubles in the shortest form
// that parses back to the same bits). JSON files are written rule by rule, never as one
// document: the text is the same as write_document(model_to_json(m)) would give.
#include <vector>

#include "apsolve/format.hpp"
#include "apsolve/output_file.hpp"
#include "binary_container.hpp"
#include "json_check.hpp"

namespace apsolve {

using nlohmann::json;

namespace {

// Everything but the rules.
json header_json(const Model& model) {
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
  return doc;
}

// Calls emit(rule) for each (state, action) pair in row order.
template <class Emit>
void for_each_rule(const Model& model, Emit&& emit) {
  const TransitionMatrix& P = model.transitions;
  std::vector<std::uint32_t> digits(model.schedule.num_factors());
  for (std::uint32_t s = 0; s < model.num_states(); ++s) {
    for (std::uint32_t a = 0; a < model.num_actions(); ++a) {
      const std::uint64_t r = model.row(s, a);
      model.schedule.decode(a, digits);
      // Zero-probability entries are kept: they are part of the CSR the reader rebuilds.
      json next = json::object();
      for (std::uint64_t j = P.row_start[r]; j < P.row_start[r + 1]; ++j)
        next[model.states[P.column[j]]] = P.value[j];
      emit(json{{"state", model.states[s]},
                {"action", digits},
                {"next", std::move(next)},
                {"reward", model.reward[r]}});
    }
  }
}

// write_text of the whole document, member by member: its top level and its rule list are
// never short enough for one line once there are two rules, and "transitions" sorts last.
void write_json_streaming(const Model& model, const std::filesystem::path& path,
                          const OutputOptions& options) {
  constexpr std::size_t kFlush = 1u << 20;
  OutputFile file(path, options);
  std::string out = "{\n";
  const json head = header_json(model);
  for (const auto& [key, value] : head.get_ref<const json::object_t&>()) {
    out += "  " + json(key).dump() + ": ";
    format_detail::write_text(value, 2, out);
    out += ",\n";
  }
  out += "  \"transitions\": [\n";
  bool first = true;
  for_each_rule(model, [&](const json& rule) {
    if (!first) out += ",\n";
    first = false;
    out += "    ";
    format_detail::write_text(rule, 4, out);
    if (out.size() >= kFlush) file.write(out), out.clear();
  });
  out += "\n  ]\n}\n";
  file.write(out);
  file.commit();
}

}  // namespace

json model_to_json(const Model& model) {
  json doc = header_json(model);
  json rules = json::array();
  rules.get_ref<json::array_t&>().reserve(model.transitions.num_rows());
  for_each_rule(model, [&](json rule) { rules.push_back(std::move(rule)); });
  doc["transitions"] = std::move(rules);
  return doc;
}

void write_model(const Model& model, const std::filesystem::path& path, const OutputOptions& options) {
  const Encoding encoding = path == "-" ? Encoding::json : encoding_for(path);
  if (encoding == Encoding::binary) return write_binary_model(model, path, options);
  if (encoding == Encoding::json && model.transitions.num_rows() >= 2)
    return write_json_streaming(model, path, options);
  write_document(model_to_json(model), path, options);
}

}  // namespace apsolve
