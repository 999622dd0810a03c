// save_solution: ap-solution/1 written member by member, never as one tree (format.hpp), in
// every encoding: one walk over the solution (stream() and the parts below) drives an encoder,
// JSON text or CBOR/MessagePack. The bytes are write_document(solution_to_json(...))'s.
// JSON: write_text puts a container on one line when its compact size fits the line, else one
// member per line. A value with more than kOneLine scalars cannot fit (each takes at least two
// characters with its comma), so such a container is written here one member per line and
// smaller ones go through write_text as trees of at most kOneLine scalars. Numbers are
// nlohmann's own text (Grisu2, shortest round-trip digits), so a reader gets the same bits back.
// CBOR and MessagePack: definite lengths, so a container's head is its member count and the
// rest is its members' encodings in order (binary_encoding.hpp), whatever the layout.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <functional>
#include <numeric>
#include <stdexcept>

#include <fmt/format.h>

#include "apsolve/format.hpp"
#include "apsolve/limits.hpp"
#include "binary_encoding.hpp"
#include "json_check.hpp"
#include "solution_json.hpp"

namespace apsolve {

namespace {

using namespace format_detail;

constexpr std::uint64_t kOneLine = 50;     // more scalars than this never fit one line
constexpr std::size_t kLineWidth = 100;    // write_text's
constexpr std::size_t kFlush = 1u << 20;

// What both encoders write into: a buffer flushed to the file past kFlush bytes.
class Buffer {
public:
  explicit Buffer(OutputFile& file) : file_(file) { out_.reserve(kFlush + 4096); }
  std::string& out() { return out_; }
  void maybe_flush() {
    if (out_.size() >= kFlush) file_.write(out_), out_.clear();
  }
  void finish() { file_.write(out_), out_.clear(); }

protected:
  OutputFile& file_;
  std::string out_;
};

// JSON text as write_document lays it out. `indent` is the column the value starts at.
class JsonText : public Buffer {
public:
  using Buffer::Buffer;
  void number(std::uint64_t v) {
    char buf[24];
    out_.append(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
  }
  void value(double v) {  // number_or_inf's text
    if (std::isinf(v)) return void(out_ += "\"inf\"");
    char buf[64];
    out_.append(buf, nlohmann::detail::to_chars(buf, buf + sizeof buf, v));
  }
  void string(const std::string& s) {  // json(s).dump() without building it where nothing needs escaping
    for (const char c : s)
      if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x80 || c == '"' || c == '\\')
        return void(out_ += json(s).dump());
    out_ += '"', out_ += s, out_ += '"';
  }
  void key(const std::string& k) { string(k), out_ += ": "; }
  void tree(const json& j, std::size_t indent) { write_text(j, indent, out_); }
  // A container of `n` members, each written by member(i), one per line (never fits one).
  template <class Member>
  void members(bool object, std::uint64_t n, std::size_t indent, Member&& member) {
    out_ += object ? "{\n" : "[\n";
    for (std::uint64_t i = 0; i < n; ++i) {
      if (i) out_ += ",\n";
      out_.append(indent + 2, ' ');
      member(i);
      maybe_flush();
    }
    out_ += '\n', out_.append(indent, ' '), out_ += object ? '}' : ']';
  }
  // A state's row of X joint actions: compact when compact_size (its dump size + 1) fits,
  // else one action per line.
  void row(const std::uint32_t* a, std::uint32_t X, std::size_t indent) {
    const std::size_t start = out_.size();
    out_ += '[';
    for (std::uint32_t x = 0; x < X; ++x) {
      if (x) out_ += ',';
      number(a[x]);
    }
    out_ += ']';
    const std::size_t room = indent < kLineWidth ? kLineWidth - indent : 0;
    if (X == 0 || out_.size() - start + 1 <= room) return;
    out_.resize(start);
    members(false, X, indent, [&](std::uint64_t x) { number(a[x]); });
  }
  void end() { out_ += '\n', finish(); }
};

// CBOR or MessagePack as nlohmann's encoders write the tree; the layout arguments are unused.
class Binary : public Buffer {
public:
  Binary(OutputFile& file, Encoding encoding) : Buffer(file), e_(encoding) {}
  void number(std::uint64_t v) { encode_unsigned(e_, v, out_); }
  void value(double v) { encode(e_, number_or_inf(v), out_); }
  void string(const std::string& s) { encode_string(e_, s, out_); }
  void key(const std::string& k) { string(k); }
  void tree(const json& j, std::size_t) { encode(e_, j, out_); }
  template <class Member>
  void members(bool object, std::uint64_t n, std::size_t, Member&& member) {
    container_head(e_, object, n, out_);
    for (std::uint64_t i = 0; i < n; ++i) member(i), maybe_flush();
  }
  void row(const std::uint32_t* a, std::uint32_t X, std::size_t) {
    container_head(e_, false, X, out_);
    for (std::uint32_t x = 0; x < X; ++x) number(a[x]);
  }
  void end() { finish(); }

private:
  Encoding e_;
};

// The walk, the same for every encoding: `Out` is JsonText or Binary.
template <class Out>
void rows(Out& out, const std::vector<std::uint32_t>& table, std::uint32_t S, std::uint32_t X, std::size_t indent) {
  out.members(false, S, indent, [&](std::uint64_t s) { out.row(table.data() + s * X, X, indent + 2); });
}

// policy.phases[t] or step_policy.steps[i] at indent 6: a tree when small, else its members in
// key order with the actions streamed.
template <class Out>
void rule(Out& out, const Model& model, std::uint32_t t, const std::vector<std::uint32_t>& table,
          const json& small_members, const std::function<json()>& as_tree) {
  const std::uint32_t S = model.num_states(), X = model.schedule.fixed_count(t);
  if (std::uint64_t{S} * X <= kOneLine) return out.tree(as_tree(), 6);
  const auto& members = small_members.get_ref<const json::object_t&>();
  auto it = members.begin();  // "actions" sorts first of every rule's keys
  out.members(true, members.size() + 1, 6, [&](std::uint64_t i) {
    if (i == 0) return out.key("actions"), rows(out, table, S, X, 8);
    out.key(it->first), out.tree(it->second, 8);
    ++it;
  });
}

template <class Out>
void policy(Out& out, const Solution& solution, const Model& model) {
  const std::uint32_t L = model.period();
  std::uint64_t scalars = 0;
  for (const auto& table : solution.policy.actions) scalars += table.size();
  if (scalars <= kOneLine) {
    json phases = json::array();
    for (std::uint32_t t = 0; t < L; ++t) phases.push_back(phase_json(solution.policy, model, t));
    return out.tree({{"layout", kPolicyLayout}, {"phases", std::move(phases)}}, 2);
  }
  out.members(true, 2, 2, [&](std::uint64_t i) {
    if (i == 0) return out.key("layout"), out.string(kPolicyLayout);
    out.key("phases");
    out.members(false, L, 4, [&](std::uint64_t t) {
      const auto phase = static_cast<std::uint32_t>(t);
      const json small = {{"phase", phase},
                          {"free_factors", factor_names(model, phase, true)},
                          {"fixed_factors", factor_names(model, phase, false)},
                          {"fixed_count", model.schedule.fixed_count(phase)}};
      rule(out, model, phase, solution.policy.actions[phase], small,
           [&] { return phase_json(solution.policy, model, phase); });
    });
  });
}

template <class Out>
void step_policy(Out& out, const StepPolicy& steps, const Model& model) {
  std::uint64_t scalars = 0;
  for (const auto& table : steps.actions) scalars += table.size();
  if (scalars <= kOneLine) return out.tree(step_policy_json(model, steps), 2);
  out.members(true, 2, 2, [&](std::uint64_t i) {
    if (i == 0) return out.key("layout"), out.string(kStepLayout);
    out.key("steps");
    out.members(false, steps.steps(), 4, [&](std::uint64_t k) {
      const auto step = static_cast<std::uint32_t>(k), t = step % model.period();
      const json small = {{"step", step}, {"phase", t}, {"fixed_count", model.schedule.fixed_count(t)}};
      rule(out, model, t, steps.actions[step], small, [&] { return step_json(steps, model, step); });
    });
  });
}

// "values" (an object, its keys sorted as nlohmann's map sorts them) and "state_order".
template <class Out>
void values(Out& out, const Solution& solution, const Model& model) {
  const std::uint32_t S = model.num_states();
  if (S <= kOneLine) {
    json v = json::object();
    for (std::uint32_t s = 0; s < S; ++s) v[model.states[s]] = number_or_inf(solution.values[s]);
    return out.tree(v, 2);
  }
  std::vector<std::uint32_t> order(S);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return model.states[a] < model.states[b]; });
  out.members(true, S, 2, [&](std::uint64_t i) { out.key(model.states[order[i]]), out.value(solution.values[order[i]]); });
}

template <class Out>
void state_order(Out& out, const Model& model) {
  if (model.num_states() <= kOneLine) return out.tree(json(model.states), 2);
  out.members(false, model.num_states(), 2, [&](std::uint64_t s) { out.string(model.states[s]); });
}

template <class Out>
void stream(const Solution& solution, const Model& model, const json& head, Out& out) {
  const auto& members = head.get_ref<const json::object_t&>();
  auto it = members.begin();
  // JSON: its fixed keys alone are longer than a line, so the document is one member per line.
  out.members(true, members.size(), 0, [&](std::uint64_t) {
    const std::string& key = it->first;
    out.key(key);
    if (key == "values") values(out, solution, model);
    else if (key == "state_order") state_order(out, model);
    else if (key == "policy") policy(out, solution, model);
    else if (key == "step_policy" && solution.step_policy) step_policy(out, *solution.step_policy, model);
    else out.tree(it->second, 2);
    ++it;
  });
  out.end();
}

}  // namespace

void save_solution(const Solution& solution, const Model& model, const std::filesystem::path& path,
                   const OutputOptions& options) {
  const Encoding encoding = path == "-" ? Encoding::json : encoding_for(path);
  const json head = solution_head(solution, model);  // checks the solution before anything is opened
  if (encoding == Encoding::binary)
    throw std::runtime_error(fmt::format("cannot write {}: the binary container (.fab) holds models only", path.string()));
  OutputFile file(path, options);
  try {
    if (encoding == Encoding::json) {
      JsonText out(file);
      stream(solution, model, head, out);
    } else {
      Binary out(file, encoding);
      stream(solution, model, head, out);
    }
  } catch (const json::exception& e) {
    throw std::runtime_error(fmt::format("cannot encode {}: {}", path.string(), e.what()));
  }
  file.commit();
}

std::uint64_t solution_write_bytes(const Solution&, const Model& model, const std::filesystem::path&) {
  // Every encoding streams: the sorted state order, the buffer, one phase's tree.
  return mul_sat(model.num_states(), 4) + 2 * kFlush + mul_sat(model.schedule.num_factors(), 1024);
}

}  // namespace apsolve
