// fa-mdp/1 writer: one rule per (state, action) pair, so that reading the file back
// reproduces every array of the model exactly (nlohmann prints doubles in the shortest form
// that parses back to the same bits). Files are written rule by rule, never as one document:
// the bytes are the same as write_document(model_to_json(m)) would give, in every encoding.
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

#include "apsolve/format.hpp"
#include "apsolve/model_sink.hpp"
#include "apsolve/output_file.hpp"
#include "binary_container.hpp"
#include "binary_encoding.hpp"
#include "json_check.hpp"

namespace apsolve {

using nlohmann::json;

namespace {

// Everything but the rules; `names` are the state names.
json header_json(const Model& model, const std::vector<std::string>& names) {
  json doc = json::object();
  doc["format"] = "fa-mdp/1";
  if (!model.name.empty()) doc["name"] = model.name;
  if (!model.description.empty()) doc["description"] = model.description;
  if (model.has_discount) doc["discount"] = model.discount;  // none: undiscounted properties only
  doc["states"] = names;
  if (!model.labels.empty()) {
    json labels = json::object();
    for (const Label& l : model.labels) {
      json& list = labels[l.name] = json::array();
      for (std::uint32_t s : l.states) list.push_back(names[s]);
    }
    doc["labels"] = std::move(labels);
  }

  json factors = json::array();
  for (const Factor& f : model.factors)
    factors.push_back({{"name", f.name}, {"values", f.values}, {"persistence", f.persistence}});
  doc["factors"] = std::move(factors);

  json initial = json::object();
  for (std::size_t s = 0; s < names.size(); ++s)
    if (model.initial[s] != 0.0) initial[names[s]] = model.initial[s];
  doc["initial"] = std::move(initial);
  return doc;
}

// Rules of one state at a time; digits_ decodes the joint action.
class RuleMaker {
public:
  RuleMaker(const Schedule& schedule, const std::vector<std::string>& names)
      : schedule_(schedule), names_(names), digits_(schedule.num_factors()) {}
  // Zero-probability entries are kept: they are part of the CSR the reader rebuilds.
  json rule(std::uint32_t s, std::uint32_t a, std::span<const std::uint32_t> column,
            std::span<const double> value, double reward) {
    schedule_.decode(a, digits_);
    // An empty row is an unavailable pair (ModelSink): the contract's "next": null, no reward.
    if (column.empty()) return json{{"state", names_[s]}, {"action", digits_}, {"next", nullptr}};
    json next = json::object();
    for (std::size_t j = 0; j < column.size(); ++j) next[names_[column[j]]] = value[j];
    return json{{"state", names_[s]}, {"action", digits_}, {"next", std::move(next)}, {"reward", reward}};
  }

private:
  const Schedule& schedule_;
  const std::vector<std::string>& names_;
  std::vector<std::uint32_t> digits_;
};

using format_detail::container_head;
using format_detail::encode;

// The document model_to_json builds, written member by member and rule by rule, never held:
// JSON as write_text lays it out (the top level and the rule list are never short enough
// for one line once there are two rules), CBOR and MessagePack with the definite lengths
// their encoders give the whole document; "transitions" sorts last. The header passed to
// begin() must outlive finish() (its names and schedule are used).
class DocumentWriter final : public ModelSink {
public:
  DocumentWriter(const std::filesystem::path& path, Encoding encoding, const OutputOptions& options)
      : file_(path, options), name_(path.string()), encoding_(encoding) {}

  void begin(const Model& header, const ModelSize& size) override {
    try {
      start(header, size);
    } catch (const json::exception& e) {
      throw std::runtime_error(fmt::format("cannot encode {}: {}", name_, e.what()));
    }
  }

  void add_row(std::span<const std::uint32_t> column, std::span<const double> value,
               double reward) override {
    if (rows_ == pairs_) throw std::logic_error("document writer: more rows than announced");
    try {
      const json rule = rules_->rule(state_, action_, column, value, reward);
      if (encoding_ == Encoding::json) {
        if (rows_) out_ += ",\n";
        out_ += "    ";
        format_detail::write_text(rule, 4, out_);
      } else {
        encode(encoding_, rule, out_);
      }
    } catch (const json::exception& e) {
      throw std::runtime_error(fmt::format("cannot encode {}: {}", name_, e.what()));
    }
    ++rows_, ++action_;
    if (out_.size() >= kFlush) file_.write(out_), out_.clear();
  }

  void end_state() override {
    if (action_ != actions_) throw std::logic_error("document writer: a state without |A| rows");
    ++state_, action_ = 0;
  }

  void finish() override {
    if (rows_ != pairs_) throw std::logic_error("document writer: fewer rows than announced");
    if (encoding_ == Encoding::json) out_ += "\n  ]\n}\n";
    file_.write(out_);
    file_.commit();
  }

private:
  void start(const Model& header, const ModelSize& size) {
    if (header.states.empty()) own_names_ = index_names(size.states);
    const std::vector<std::string>& names = header.states.empty() ? own_names_ : header.states;
    actions_ = static_cast<std::uint32_t>(size.actions);
    pairs_ = size.pairs;
    rules_.emplace(header.schedule, names);
    const json head = header_json(header, names);
    const auto& members = head.get_ref<const json::object_t&>();
    if (encoding_ == Encoding::json) {
      out_ = "{\n";
      for (const auto& [key, value] : members) {
        out_ += "  " + json(key).dump() + ": ";
        format_detail::write_text(value, 2, out_);
        out_ += ",\n";
      }
      out_ += "  \"transitions\": [\n";
      return;
    }
    container_head(encoding_, true, members.size() + 1, out_);
    for (const auto& [key, value] : members) encode(encoding_, json(key), out_), encode(encoding_, value, out_);
    encode(encoding_, json("transitions"), out_);
    container_head(encoding_, false, pairs_, out_);
  }

  static constexpr std::size_t kFlush = 1u << 20;
  OutputFile file_;
  std::string name_;
  Encoding encoding_;
  std::vector<std::string> own_names_;
  std::optional<RuleMaker> rules_;
  std::string out_;
  std::uint32_t actions_ = 0, state_ = 0, action_ = 0;
  std::uint64_t rows_ = 0, pairs_ = 0;
};

// Collects the model and writes it with write_model at finish(): a one-rule JSON document,
// which write_text may put on fewer lines.
class CollectingWriter final : public ModelSink {
public:
  CollectingWriter(std::filesystem::path path, const OutputOptions& options)
      : path_(std::move(path)), options_(options) {}
  void begin(const Model& header, const ModelSize& size) override { model_.begin(header, size); }
  void add_row(std::span<const std::uint32_t> column, std::span<const double> value,
               double reward) override {
    model_.add_row(column, value, reward);
  }
  void end_state() override { model_.end_state(); }
  void finish() override {
    model_.finish();
    write_model(model_.take(), path_, options_);
  }

private:
  std::filesystem::path path_;
  OutputOptions options_;
  ModelBuilder model_;
};

}  // namespace

std::unique_ptr<ModelSink> model_writer(const std::filesystem::path& path, const ModelSize& size,
                                        const OutputOptions& options) {
  const Encoding encoding = path == "-" ? Encoding::json : encoding_for(path);
  if (encoding == Encoding::binary) return binary_model_writer(path, options);
  if (encoding == Encoding::json && size.pairs < 2) return std::make_unique<CollectingWriter>(path, options);
  return std::make_unique<DocumentWriter>(path, encoding, options);
}

json model_to_json(const Model& model) {
  json doc = header_json(model, model.states);
  json rules = json::array();
  rules.get_ref<json::array_t&>().reserve(model.transitions.num_rows());
  RuleMaker maker(model.schedule, model.states);
  const TransitionMatrix& P = model.transitions;
  for (std::uint32_t s = 0; s < model.num_states(); ++s)
    for (std::uint32_t a = 0; a < model.num_actions(); ++a) {
      const std::uint64_t r = model.row(s, a), b = P.row_start()[r], n = P.row_start()[r + 1] - b;
      rules.push_back(maker.rule(s, a, {P.column().data() + b, n}, {P.value().data() + b, n}, model.reward[r]));
    }
  doc["transitions"] = std::move(rules);
  return doc;
}

void write_model(const Model& model, const std::filesystem::path& path, const OutputOptions& options) {
  const Encoding encoding = path == "-" ? Encoding::json : encoding_for(path);
  if (encoding == Encoding::binary) return write_binary_model(model, path, options);
  if (encoding != Encoding::json || model.transitions.num_rows() >= 2) {
    DocumentWriter writer(path, encoding, options);
    return emit_model(model, writer);
  }
  write_document(model_to_json(model), path, options);
}

}  // namespace apsolve
