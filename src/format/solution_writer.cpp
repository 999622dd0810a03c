// save_solution: ap-solution/1 written member by member, never as one tree (format.hpp).
// The bytes are write_document(solution_to_json(...))'s: write_text puts a container on one
// line when its compact size fits the line, else one member per line. A value with more than
// kOneLine scalars cannot fit (each takes at least two characters with its comma), so such a
// container is written here one member per line and smaller ones go through write_text as
// trees of at most kOneLine scalars. Numbers are nlohmann's own text (Grisu2, shortest
// round-trip digits), so a reader gets the same bits back.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <functional>
#include <numeric>
#include <stdexcept>

#include <fmt/format.h>

#include "apsolve/format.hpp"
#include "apsolve/limits.hpp"
#include "json_check.hpp"
#include "solution_json.hpp"

namespace apsolve {

namespace {

using namespace format_detail;

constexpr std::uint64_t kOneLine = 50;     // more scalars than this never fit one line
constexpr std::size_t kLineWidth = 100;    // write_text's
constexpr std::size_t kFlush = 1u << 20;

class Text {
public:
  explicit Text(OutputFile& file) : file_(file) { out_.reserve(kFlush + 4096); }
  std::string& out() { return out_; }
  void maybe_flush() {
    if (out_.size() >= kFlush) file_.write(out_), out_.clear();
  }
  void finish() { file_.write(out_), out_.clear(); }

  void pad(std::size_t n) { out_.append(n, ' '); }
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
  // write_text's layout of a list of `n` members at `indent`, each written by member(i).
  template <class Member>
  void members(bool object, std::uint64_t n, std::size_t indent, Member&& member) {
    out_ += object ? "{\n" : "[\n";
    for (std::uint64_t i = 0; i < n; ++i) {
      if (i) out_ += ",\n";
      pad(indent + 2);
      member(i);
      maybe_flush();
    }
    out_ += '\n', pad(indent), out_ += object ? '}' : ']';
  }

private:
  OutputFile& file_;
  std::string out_;
};

// A state's row of X joint actions at `indent`: compact when compact_size (its dump size + 1)
// fits, else one action per line.
void row(Text& text, const std::uint32_t* a, std::uint32_t X, std::size_t indent) {
  std::string& out = text.out();
  const std::size_t start = out.size();
  out += '[';
  for (std::uint32_t x = 0; x < X; ++x) {
    if (x) out += ',';
    text.number(a[x]);
  }
  out += ']';
  const std::size_t room = indent < kLineWidth ? kLineWidth - indent : 0;
  if (X == 0 || out.size() - start + 1 <= room) return;
  out.resize(start);
  text.members(false, X, indent, [&](std::uint64_t x) { text.number(a[x]); });
}

void rows(Text& text, const std::vector<std::uint32_t>& table, std::uint32_t S, std::uint32_t X, std::size_t indent) {
  text.members(false, S, indent, [&](std::uint64_t s) { row(text, table.data() + s * X, X, indent + 2); });
}

// policy.phases[t] or step_policy.steps[i] at indent 6: a tree when small, else its members in
// key order with the actions streamed.
void rule(Text& text, const Model& model, std::uint32_t t, const std::vector<std::uint32_t>& table,
          const json& small_members, const std::function<json()>& as_tree) {
  const std::uint32_t S = model.num_states(), X = model.schedule.fixed_count(t);
  if (std::uint64_t{S} * X <= kOneLine) return write_text(as_tree(), 6, text.out());
  const auto& members = small_members.get_ref<const json::object_t&>();
  auto it = members.begin();  // "actions" sorts first of every rule's keys
  text.members(true, members.size() + 1, 6, [&](std::uint64_t i) {
    if (i == 0) return text.out() += "\"actions\": ", rows(text, table, S, X, 8);
    text.string(it->first), text.out() += ": ", write_text(it->second, 8, text.out());
    ++it;
  });
}

void policy(Text& text, const Solution& solution, const Model& model) {
  const std::uint32_t L = model.period();
  std::uint64_t scalars = 0;
  for (const auto& table : solution.policy.actions) scalars += table.size();
  if (scalars <= kOneLine) {
    json phases = json::array();
    for (std::uint32_t t = 0; t < L; ++t) phases.push_back(phase_json(solution.policy, model, t));
    return write_text({{"layout", kPolicyLayout}, {"phases", std::move(phases)}}, 2, text.out());
  }
  text.members(true, 2, 2, [&](std::uint64_t i) {
    if (i == 0) return text.out() += "\"layout\": ", text.string(kPolicyLayout);
    text.out() += "\"phases\": ";
    text.members(false, L, 4, [&](std::uint64_t t) {
      const auto phase = static_cast<std::uint32_t>(t);
      const json small = {{"phase", phase},
                          {"free_factors", factor_names(model, phase, true)},
                          {"fixed_factors", factor_names(model, phase, false)},
                          {"fixed_count", model.schedule.fixed_count(phase)}};
      rule(text, model, phase, solution.policy.actions[phase], small,
           [&] { return phase_json(solution.policy, model, phase); });
    });
  });
}

void step_policy(Text& text, const StepPolicy& steps, const Model& model) {
  std::uint64_t scalars = 0;
  for (const auto& table : steps.actions) scalars += table.size();
  if (scalars <= kOneLine) return write_text(step_policy_json(model, steps), 2, text.out());
  text.members(true, 2, 2, [&](std::uint64_t i) {
    if (i == 0) return text.out() += "\"layout\": ", text.string(kStepLayout);
    text.out() += "\"steps\": ";
    text.members(false, steps.steps(), 4, [&](std::uint64_t k) {
      const auto step = static_cast<std::uint32_t>(k), t = step % model.period();
      const json small = {{"step", step}, {"phase", t}, {"fixed_count", model.schedule.fixed_count(t)}};
      rule(text, model, t, steps.actions[step], small, [&] { return step_json(steps, model, step); });
    });
  });
}

// "values" (an object, its keys sorted as nlohmann's map sorts them) and "state_order".
void values(Text& text, const Solution& solution, const Model& model) {
  const std::uint32_t S = model.num_states();
  if (S <= kOneLine) {
    json v = json::object();
    for (std::uint32_t s = 0; s < S; ++s) v[model.states[s]] = number_or_inf(solution.values[s]);
    return write_text(v, 2, text.out());
  }
  std::vector<std::uint32_t> order(S);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return model.states[a] < model.states[b]; });
  text.members(true, S, 2, [&](std::uint64_t i) {
    text.string(model.states[order[i]]), text.out() += ": ", text.value(solution.values[order[i]]);
  });
}

void state_order(Text& text, const Model& model) {
  if (model.num_states() <= kOneLine) return write_text(json(model.states), 2, text.out());
  text.members(false, model.num_states(), 2, [&](std::uint64_t s) { text.string(model.states[s]); });
}

void stream(const Solution& solution, const Model& model, OutputFile& file) {
  const json head = solution_head(solution, model);
  Text text(file);
  const auto& members = head.get_ref<const json::object_t&>();
  auto it = members.begin();
  // Its fixed keys alone are longer than a line, so the document is always one member per line.
  text.members(true, members.size(), 0, [&](std::uint64_t) {
    const std::string& key = it->first;
    text.string(key), text.out() += ": ";
    if (key == "values") values(text, solution, model);
    else if (key == "state_order") state_order(text, model);
    else if (key == "policy") policy(text, solution, model);
    else if (key == "step_policy" && solution.step_policy) step_policy(text, *solution.step_policy, model);
    else write_text(it->second, 2, text.out());
    ++it;
  });
  text.out() += '\n';
  text.finish();
}

}  // namespace

void save_solution(const Solution& solution, const Model& model, const std::filesystem::path& path,
                   const OutputOptions& options) {
  if (encoding_for(path) != Encoding::json) return write_document(solution_to_json(solution, model), path, options);
  OutputFile file(path, options);
  try {
    stream(solution, model, file);
  } catch (const json::exception& e) {
    throw std::runtime_error(fmt::format("cannot encode {}: {}", path.string(), e.what()));
  }
  file.commit();
}

std::uint64_t solution_write_bytes(const Solution& solution, const Model& model, const std::filesystem::path& path) {
  const std::uint64_t S = model.num_states();
  if (encoding_for(path) == Encoding::json)  // the sorted state order, the buffer, one phase's tree
    return mul_sat(S, 4) + 2 * kFlush + mul_sat(model.schedule.num_factors(), 1024);
  // The tree and its encoding are held at once: 16 bytes a value and at least two of text an
  // entry, 40 an array per (phase or step, state), 1 KiB a phase object (its keys, factor lists
  // and text; measured: 1.17 GB for the 988,027 phases of persistences 997 and 991).
  std::uint64_t entries = 0, tables = 0;
  for (const auto& table : solution.policy.actions) entries += table.size(), ++tables;
  if (solution.step_policy)
    for (const auto& table : solution.step_policy->actions) entries += table.size(), ++tables;
  return add_sat(add_sat(mul_sat(entries, 18), mul_sat(mul_sat(tables, S), 40)),
                 add_sat(mul_sat(tables, 1024), mul_sat(S, 64)));
}

}  // namespace apsolve
