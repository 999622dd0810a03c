// ap-solution/1 read back against its model. load_solution streams: the per-state containers
// (values, state_order, each phase's and each step's actions) are checked and stored element by
// element as the parser completes them and then dropped, so what is held is the typed Solution
// plus the small rest of the document as a tree. solution_from_json walks the same containers
// in a tree. A problem in a streamed container is kept and raised at that container's turn in
// the checks below, so a file with one problem gets the same message (file, JSON Pointer, what)
// wherever its container stands in the file; with several in one container, the first in the
// file is reported.
// Policy layout "phase-state-fixed" (docs/formats.md):
//   policy.phases[t].actions[s][x] = PeriodicPolicy::actions[t][s * X_t + x].
#include <cmath>
#include <exception>
#include <algorithm>
#include <optional>
#include <span>
#include <stdexcept>
#include <string_view>

#include <fmt/format.h>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/limits.hpp"
#include "apsolve/table_layout.hpp"
#include "json_check.hpp"
#include "solution_json.hpp"

namespace apsolve {

namespace {

using namespace format_detail;

constexpr double kDiscountTolerance = 1e-12;
// Tags of the streamed containers: values, state_order, policy phase t (kPhases + t), then
// step i (kPhases + L + i).
constexpr std::uint64_t kValues = 0, kStateOrder = 1, kPhases = 2;

class SolutionReader {
public:
  SolutionReader(std::string file, const Model& model, std::uint64_t memory_limit)
      : file_(std::move(file)), check_(file_), model_(model), limit_(memory_limit_or_default(memory_limit)),
        S_(model.num_states()), L_(model.period()) {
    policy_.actions.resize(L_);
  }
  // ElementStream's halves: which containers stream, and each element of one.
  std::optional<std::uint64_t> container(const std::string& pointer, bool array);
  bool element(std::uint64_t tag, const json& e, std::uint64_t index, const std::string& key);
  void row(std::uint64_t tag, std::span<const std::uint64_t> values, std::uint64_t index);

  Solution read(const json& doc);
  StepPolicy read_steps(const json& doc);  // "step_policy"

private:
  struct Section {
    bool open = false;  // streamed, or walked in the tree
    std::uint64_t count = 0;
    std::exception_ptr problem;  // the first
  };
  Section& open(std::uint64_t tag);
  // A container's elements still in the tree: all of them in solution_from_json's, none of a
  // streamed one (the parser dropped each after element()).
  void walk(std::uint64_t tag, const json& container);
  // Its element count, checked against S, then its problem, each at `at`.
  void settle(std::uint64_t tag, const Ptr& at, const std::string& count_problem);

  std::optional<std::uint32_t> state_of(const std::string& key);
  void take_value(const std::string& key, const json& v);
  void take_state(std::uint64_t s, const json& v);
  void take_row(std::uint32_t t, std::uint64_t s, const json& row);
  void take_step_row(std::uint64_t i, std::uint64_t s, const json& row);
  bool stores(std::uint32_t t, std::uint64_t s, std::span<const std::uint64_t> row, std::vector<std::uint32_t>& table) const;

  void read_values(const json& doc, Solution& out);
  void read_policy(const json& doc, Solution& out);
  void read_phase(std::uint32_t t, const json& phase, const Ptr& at);
  double read_number_or_inf(const json& v, const Ptr& at, std::string_view what) const {
    if (v.is_string() && v.get_ref<const std::string&>() == "inf") return HUGE_VAL;
    return check_.finite(v, at, what);
  }
  void names_match(const json& v, const Ptr& at, const std::vector<std::string>& expected,
                   std::string_view what) const;
  void reserve(std::uint64_t bytes);

  std::string file_;
  Checker check_;
  const Model& model_;
  const std::uint64_t limit_;
  const std::uint32_t S_, L_;
  const Ptr root_;
  std::vector<Section> sections_;
  std::uint64_t held_ = 0;  // bytes of the typed tables below
  NameIndex counted_ = NameIndex::counted(S_);
  NameIndex index_;  // state names, built at the first value that is not its state's decimal
  bool indexed_ = false;
  std::vector<double> values_;
  std::vector<bool> seen_;
  PeriodicPolicy policy_;
  std::vector<std::vector<std::uint32_t>> steps_;
};

// "/policy/phases/12/actions" with prefix "/policy/phases/": 12.
std::optional<std::uint64_t> indexed(const std::string& p, std::string_view prefix) {
  constexpr std::string_view suffix = "/actions";
  if (!p.starts_with(prefix) || !p.ends_with(suffix) || p.size() <= prefix.size() + suffix.size()) return std::nullopt;
  const std::string_view digits(p.data() + prefix.size(), p.size() - prefix.size() - suffix.size());
  if (digits.size() > 9 || (digits.size() > 1 && digits[0] == '0')) return std::nullopt;
  std::uint64_t n = 0;
  for (const char c : digits) {
    if (c < '0' || c > '9') return std::nullopt;
    n = n * 10 + std::uint64_t(c - '0');
  }
  return n;
}

std::optional<std::uint64_t> SolutionReader::container(const std::string& p, bool array) {
  std::optional<std::uint64_t> tag;
  if (p == "/values") tag = array ? std::nullopt : std::optional<std::uint64_t>(kValues);
  else if (!array) return std::nullopt;
  else if (p == "/state_order") tag = kStateOrder;
  else if (const auto t = indexed(p, "/policy/phases/"); t && *t < L_) tag = kPhases + *t;
  else if (const auto i = indexed(p, "/step_policy/steps/")) tag = kPhases + L_ + *i;
  if (tag) open(*tag);
  return tag;
}

void SolutionReader::reserve(std::uint64_t bytes) {
  held_ = add_sat(held_, bytes);
  if (held_ > limit_)
    throw ResourceError(fmt::format("reading the solution {} (its per-state tables)", file_), held_, limit_);
}

SolutionReader::Section& SolutionReader::open(std::uint64_t tag) {
  if (sections_.size() <= tag) sections_.resize(tag + 1);
  Section& sec = sections_[tag];
  if (sec.open) return sec;
  sec.open = true;
  if (tag == kValues) {
    reserve(std::uint64_t{S_} * 9);
    values_.assign(S_, 0.0);
    seen_.assign(S_, false);
  } else if (tag >= kPhases && tag < kPhases + L_) {
    const std::uint32_t t = static_cast<std::uint32_t>(tag - kPhases);
    const std::uint64_t n = std::uint64_t{S_} * model_.schedule.fixed_count(t);
    reserve(4 * n);
    policy_.actions[t].assign(n, 0);
  } else if (tag >= kPhases + L_) {
    const std::uint64_t i = tag - kPhases - L_;
    const std::uint64_t n = std::uint64_t{S_} * model_.schedule.fixed_count(static_cast<std::uint32_t>(i % L_));
    reserve(4 * n + 24);
    if (steps_.size() <= i) steps_.resize(i + 1);
    steps_[i].assign(n, 0);
  }
  return sec;
}

bool SolutionReader::element(std::uint64_t tag, const json& e, std::uint64_t index, const std::string& key) {
  Section& sec = sections_[tag];
  ++sec.count;
  if (sec.problem) return true;  // the first problem is the one reported
  try {
    if (tag == kValues) take_value(key, e);
    else if (tag == kStateOrder) take_state(index, e);
    else if (tag < kPhases + L_) take_row(static_cast<std::uint32_t>(tag - kPhases), index, e);
    else take_step_row(tag - kPhases - L_, index, e);
  } catch (const InputError&) {
    sec.problem = std::current_exception();
  }
  return true;
}

// A row the parser gathered without a tree (ElementStream::row): stored at once when it is
// right; anything else goes to element() as the tree it stands for, so every message is the
// tree reader's.
void SolutionReader::row(std::uint64_t tag, std::span<const std::uint64_t> values, std::uint64_t index) {
  if (tag >= kPhases && index < S_ && !sections_[tag].problem) {
    const bool step = tag >= kPhases + L_;
    const std::uint64_t i = tag - kPhases - (step ? L_ : 0);
    const auto t = static_cast<std::uint32_t>(step ? i % L_ : i);
    if (stores(t, index, values, step ? steps_[i] : policy_.actions[t])) return void(++sections_[tag].count);
  }
  element(tag, json(std::vector<std::uint64_t>(values.begin(), values.end())), index, {});
}

// Whether row s of a phase-t table has X_t entries, each an action that is available in s and
// keeps its fixed part (what take_row and take_step_row accept from unsigned integers); if so
// it is stored.
bool SolutionReader::stores(std::uint32_t t, std::uint64_t s, std::span<const std::uint64_t> row,
                            std::vector<std::uint32_t>& table) const {
  const std::uint32_t X = model_.schedule.fixed_count(t), A = model_.num_actions();
  if (row.size() != X) return false;
  const auto state = static_cast<std::uint32_t>(s);
  for (std::uint32_t x = 0; x < X; ++x) {
    if (row[x] >= A) return false;
    const auto a = static_cast<std::uint32_t>(row[x]);
    if (!model_.is_available(model_.row(state, a)) || !is_candidate(model_, t, state, x, a)) return false;
  }
  std::copy(row.begin(), row.end(), table.begin() + static_cast<std::ptrdiff_t>(s * X));
  return true;
}

void SolutionReader::walk(std::uint64_t tag, const json& c) {
  open(tag);
  if (c.is_object()) {
    for (const auto& [key, value] : c.get_ref<const json::object_t&>()) element(tag, value, 0, key);
  } else {
    const auto& list = c.get_ref<const json::array_t&>();
    for (std::uint64_t i = 0; i < list.size(); ++i) element(tag, list[i], i, {});
  }
}

void SolutionReader::settle(std::uint64_t tag, const Ptr& at, const std::string& count_problem) {
  const Section& sec = sections_[tag];
  if (tag != kValues && sec.count != S_) check_.fail(at, count_problem);
  if (sec.problem) std::rethrow_exception(sec.problem);
}

std::optional<std::uint32_t> SolutionReader::state_of(const std::string& key) {
  // Count-form names ("0" .. "S-1": apgen's, PRISM's) need no table: the decimal first.
  if (const auto s = counted_.find(key); s && model_.states[*s] == key) return s;
  if (!indexed_) {
    index_.reserve(S_);
    for (std::uint32_t s = 0; s < S_; ++s) index_.add(model_.states[s], s);
    indexed_ = true;
  }
  return index_.find(key);
}

void SolutionReader::take_value(const std::string& key, const json& v) {
  const Ptr at(root_, "values");
  const Ptr ak(at, key);
  const auto s = state_of(key);
  if (!s) check_.fail(ak, "unknown state name " + quote(key));
  // A tree refuses a repeated key when it is parsed; a streamed object is checked here.
  if (seen_[*s]) check_.fail(ak, fmt::format("duplicate key \"{}\" (each key may appear once per object)", key));
  values_[*s] = read_number_or_inf(v, ak, "a value");
  seen_[*s] = true;
}

void SolutionReader::take_state(std::uint64_t s, const json& v) {
  if (s >= S_) return;  // the count is checked first
  const Ptr at(root_, "state_order");
  const Ptr as(at, s);
  if (check_.string(v, as, "a state name") != model_.states[s])
    check_.fail(as, fmt::format("state {} is {} in the model", s, quote(model_.states[s])));
}

void SolutionReader::take_row(std::uint32_t t, std::uint64_t s, const json& row) {
  if (s >= S_) return;
  const Schedule& sc = model_.schedule;
  const std::uint32_t X = sc.fixed_count(t);
  const Ptr at_policy(root_, "policy"), at_phases(at_policy, "phases"), at_t(at_phases, t);
  const Ptr at_actions(at_t, "actions"), as(at_actions, s);
  const auto& list = check_.list(row, as, "a state's actions");
  if (list.size() != X)
    check_.fail(as, fmt::format("{} actions are given, phase {} has {} fixed parts", list.size(), t, X));
  const auto state = static_cast<std::uint32_t>(s);
  for (std::uint32_t x = 0; x < X; ++x) {
    const Ptr ax(as, x);
    const auto a = static_cast<std::uint32_t>(check_.integer(list[x], ax, "a joint action", 0, sc.num_actions() - 1));
    if (!model_.is_available(model_.row(state, a)))
      check_.fail(ax, fmt::format("action {} {} is not available in state \"{}\"", a, model_.action_label(a),
                                  model_.states[state]));
    if (!is_candidate(model_, t, state, x, a))  // under a mask a released hold may change it
      check_.fail(ax, fmt::format("action {} {} changes a factor that is fixed at phase {} "
                                  "(its fixed part is {}, not {})",
                                  a, model_.action_label(a), t, sc.fixed_part(t, a), x));
    policy_.actions[t][s * X + x] = a;
  }
}

void SolutionReader::take_step_row(std::uint64_t i, std::uint64_t s, const json& row) {
  if (s >= S_) return;
  const std::uint32_t t = static_cast<std::uint32_t>(i % L_), X = model_.schedule.fixed_count(t);
  const std::uint32_t A = model_.num_actions();
  const Ptr at_sp(root_, "step_policy"), at_steps(at_sp, "steps"), at_i(at_steps, i);
  const Ptr at_actions(at_i, "actions"), as(at_actions, s);
  if (!row.is_array() || row.size() != X) check_.fail(as, fmt::format("expected {} joint action(s)", X));
  const auto state = static_cast<std::uint32_t>(s);
  for (std::uint32_t x = 0; x < X; ++x) {
    const Ptr ax(as, x);
    if (!row[x].is_number_unsigned() || row[x].get<std::uint64_t>() >= A)
      check_.fail(ax, fmt::format("expected a joint action below {}", A));
    const auto a = row[x].get<std::uint32_t>();
    if (!model_.is_available(model_.row(state, a)))
      check_.fail(ax, fmt::format("joint action {} is not available in state \"{}\"", a, model_.states[state]));
    if (!is_candidate(model_, t, state, x, a))  // a c-persistent rule keeps the held values
      check_.fail(ax, fmt::format("joint action {} changes a factor that is held at phase {}", a, t));
    steps_[i][s * X + x] = a;
  }
}

Solution SolutionReader::read(const json& doc) {
  if (!doc.is_object())
    check_.fail(root_, "a solution must be a JSON object, got " + describe(doc));
  const Ptr at_format(root_, "format");
  const json& format = check_.need(doc, "format", root_);
  if (!format.is_string() || format.get_ref<const std::string&>() != "ap-solution/1")
    check_.fail(at_format, "format must be the string \"ap-solution/1\", got " + describe(format));

  Solution out;
  out.model = check_.string(check_.need(doc, "model", root_), Ptr(root_, "model"), "model");
  out.method = check_.string(check_.need(doc, "method", root_), Ptr(root_, "method"), "method");

  const Ptr at_discount(root_, "discount");
  out.discount = check_.finite(check_.need(doc, "discount", root_), at_discount, "discount");
  if (!(std::abs(out.discount - model_.discount) <= kDiscountTolerance))
    check_.fail(at_discount, fmt::format("discount {} differs from the model's {}", out.discount,
                                         model_.discount));

  const Ptr at_c(root_, "persistence");
  const auto& c = check_.list(check_.need(doc, "persistence", root_), at_c, "persistence");
  const auto& expected_c = model_.schedule.persistence();
  if (c.size() != expected_c.size())
    check_.fail(at_c, fmt::format("persistence has {} entries, the model has {} factors", c.size(),
                                  expected_c.size()));
  for (std::uint32_t k = 0; k < c.size(); ++k) {
    const Ptr ak(at_c, k);
    const auto ck = check_.integer(c[k], ak, "persistence", 1, UINT32_MAX);
    if (ck != expected_c[k])
      check_.fail(ak, fmt::format("persistence {} differs from the model's {} for factor {}", ck,
                                  expected_c[k], quote(model_.factors[k].name)));
    out.persistence.push_back(static_cast<std::uint32_t>(ck));
  }
  const Ptr at_L(root_, "period");
  out.period = static_cast<std::uint32_t>(
      check_.integer(check_.need(doc, "period", root_), at_L, "period", 1, UINT32_MAX));
  if (out.period != L_)
    check_.fail(at_L, fmt::format("period {} differs from the model's period {}", out.period, L_));

  out.converged =
      check_.boolean(check_.need(doc, "converged", root_), Ptr(root_, "converged"), "converged");
  out.objective = read_number_or_inf(check_.need(doc, "objective", root_), Ptr(root_, "objective"), "objective");
  read_values(doc, out);

  const Ptr at_bound(root_, "error_bound");
  const json& bound = check_.need(doc, "error_bound", root_);
  if (!bound.is_null()) {
    out.error_bound = check_.finite(bound, at_bound, "error_bound");
    if (*out.error_bound < 0.0) check_.fail(at_bound, "error_bound must not be negative");
  }
  read_policy(doc, out);
  if (const json* steps = check_.find(doc, "step_policy")) out.step_policy = read_steps(*steps);

  const Ptr at_seconds(root_, "seconds");
  out.seconds = check_.finite(check_.need(doc, "seconds", root_), at_seconds, "seconds");
  if (out.seconds < 0.0) check_.fail(at_seconds, "seconds must not be negative");
  if (const json* it = check_.find(doc, "iterations"))
    out.iterations = check_.integer(*it, Ptr(root_, "iterations"), "iterations", 0, UINT64_MAX);

  static const char* const known[] = {"format",    "model",      "method",      "discount",
                                      "persistence", "period",   "converged",   "objective",
                                      "values",    "state_order", "error_bound", "policy",
                                      "seconds",   "iterations", "step_policy"};
  for (const auto& [key, value] : doc.get_ref<const json::object_t&>()) {
    bool is_known = false;
    for (const char* k : known) is_known = is_known || key == k;
    if (!is_known) out.extra[key] = value;
  }
  return out;
}

void SolutionReader::read_values(const json& doc, Solution& out) {
  if (const json* order = check_.find(doc, "state_order")) {
    const Ptr at(root_, "state_order");
    check_.list(*order, at, "state_order");
    walk(kStateOrder, *order);
    settle(kStateOrder, at, fmt::format("state_order lists {} states, the model has {}", sections_[kStateOrder].count, S_));
  }
  const Ptr at(root_, "values");
  const json& values = check_.need(doc, "values", root_);
  check_.object(values, at, "values (an object state -> value)");
  walk(kValues, values);
  settle(kValues, at, {});
  for (std::uint32_t s = 0; s < S_; ++s)
    if (!seen_[s]) check_.fail(at, "no value for state " + quote(model_.states[s]));
  out.values = std::move(values_);
  out.states = model_.states;
}

void SolutionReader::read_policy(const json& doc, Solution& out) {
  const Ptr at(root_, "policy");
  const json& policy = check_.need(doc, "policy", root_);
  check_.object(policy, at, "policy");
  const Ptr at_layout(at, "layout");
  const json& layout = check_.need(policy, "layout", at);
  if (!layout.is_string() || layout.get_ref<const std::string&>() != kPolicyLayout)
    check_.fail(at_layout, fmt::format("layout must be the string \"{}\", got {}", kPolicyLayout,
                                       describe(layout)));
  const Ptr at_phases(at, "phases");
  const auto& phases = check_.list(check_.need(policy, "phases", at), at_phases, "phases");
  if (phases.size() != L_)
    check_.fail(at_phases, fmt::format("the policy has {} phases, the model's period is {}", phases.size(), L_));
  for (std::uint32_t t = 0; t < L_; ++t) read_phase(t, phases[t], Ptr(at_phases, t));
  out.policy = std::move(policy_);
  try {
    TableLayout(model_.schedule, S_).check(out.policy, true, &model_);  // a released hold's entry too
  } catch (const std::invalid_argument& e) {
    check_.fail(at, e.what());
  }
}

void SolutionReader::read_phase(std::uint32_t t, const json& phase, const Ptr& at) {
  const std::uint32_t X = model_.schedule.fixed_count(t);
  check_.object(phase, at, "a phase");
  // The descriptive members are optional; where present they must describe this model.
  if (const json* v = check_.find(phase, "phase")) {
    const Ptr ap(at, "phase");
    if (check_.integer(*v, ap, "phase", 0, UINT32_MAX) != t)
      check_.fail(ap, fmt::format("phase {} is listed at position {}", v->dump(), t));
  }
  if (const json* v = check_.find(phase, "fixed_count")) {
    const Ptr ax(at, "fixed_count");
    if (check_.integer(*v, ax, "fixed_count", 1, UINT32_MAX) != X)
      check_.fail(ax, fmt::format("fixed_count is {}, the model has {} fixed parts at phase {}",
                                  v->dump(), X, t));
  }
  if (const json* v = check_.find(phase, "free_factors"))
    names_match(*v, Ptr(at, "free_factors"), factor_names(model_, t, true), "free factors");
  if (const json* v = check_.find(phase, "fixed_factors"))
    names_match(*v, Ptr(at, "fixed_factors"), factor_names(model_, t, false), "fixed factors");

  const Ptr at_actions(at, "actions");
  const json& rows = check_.need(phase, "actions", at);
  check_.list(rows, at_actions, "actions");
  walk(kPhases + t, rows);
  settle(kPhases + t, at_actions, fmt::format("actions has {} entries, one per state ({}) is required",
                                              sections_[kPhases + t].count, S_));
}

StepPolicy SolutionReader::read_steps(const json& doc) {
  const Ptr at(root_, "step_policy");
  const json* layout = doc.is_object() ? check_.find(doc, "layout") : nullptr;
  const json* steps = doc.is_object() ? check_.find(doc, "steps") : nullptr;
  if (!layout || !layout->is_string() || layout->get_ref<const std::string&>() != kStepLayout || !steps ||
      !steps->is_array())
    check_.fail(at, "expected {\"layout\": \"step-state-fixed\", \"steps\": [...]}");
  const Ptr at_steps(at, "steps");
  StepPolicy out;
  out.actions.resize(steps->size());
  for (std::uint64_t i = 0; i < steps->size(); ++i) {
    const Ptr at_i(at_steps, i);
    const json& st = (*steps)[i];
    const std::uint32_t t = static_cast<std::uint32_t>(i % L_), X = model_.schedule.fixed_count(t);
    const std::string shape = fmt::format("expected an object whose \"actions\" holds one list per state ({})", S_);
    const json* actions = st.is_object() ? check_.find(st, "actions") : nullptr;
    if (!actions || !actions->is_array()) check_.fail(at_i, shape);
    const std::uint64_t tag = kPhases + L_ + i;
    walk(tag, *actions);
    if (sections_[tag].count != S_) check_.fail(at_i, shape);
    auto same = [&](const char* key, std::uint32_t expected) {
      const json* v = check_.find(st, key);
      return v && v->is_number_unsigned() && v->get<std::uint64_t>() == expected;
    };
    if (!same("phase", t) || !same("fixed_count", X))
      check_.fail(at_i, fmt::format("step {} has phase {} with {} fixed part(s) under this model's persistence", i, t, X));
    settle(tag, at_i, {});
    out.actions[i] = std::move(steps_[i]);
  }
  return out;
}

void SolutionReader::names_match(const json& v, const Ptr& at,
                                 const std::vector<std::string>& expected,
                                 std::string_view what) const {
  const auto& list = check_.list(v, at, what);
  bool same = list.size() == expected.size();
  for (std::size_t i = 0; same && i < list.size(); ++i)
    same = list[i].is_string() && list[i].get_ref<const std::string&>() == expected[i];
  if (!same)
    check_.fail(at, fmt::format("the {} do not match the model's: expected {}", what,
                                json(expected).dump()));
}

std::string source_name(const std::filesystem::path& path) { return path == "-" ? "<stdin>" : path.string(); }

}  // namespace

Solution solution_from_json(const nlohmann::json& doc, const std::string& file, const Model& model) {
  return SolutionReader(file, model, 0).read(doc);
}

StepPolicy step_policy_from_json(const nlohmann::json& doc, const Model& model, const std::string& file) {
  return SolutionReader(file, model, 0).read_steps(doc);
}

// Any encoding: JSON, CBOR and MessagePack all go through the one SAX parse.
Solution load_solution(const std::filesystem::path& path, const Model& model, const LoadOptions& options) {
  SolutionReader reader(source_name(path), model, options.memory_limit);
  const ElementStream stream{
      [&](const std::string& pointer, bool array) { return reader.container(pointer, array); },
      [&](const json&, std::uint64_t tag, json& e, std::uint64_t index, const std::string& key) {
        return reader.element(tag, e, index, key);
      },
      true,
      [&](std::uint64_t tag, std::span<const std::uint64_t> row, std::uint64_t index) { reader.row(tag, row, index); }};
  json doc;
  stream_document(path, options.memory_limit, doc, stream, options.stop);
  return reader.read(doc);
}

}  // namespace apsolve
