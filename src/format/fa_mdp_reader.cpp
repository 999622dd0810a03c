// fa-mdp/1 reader. Pairs are never matched against the rule list: rules are walked in file
// order and each claims the (state, action) pairs it covers that no earlier rule claimed,
// which is first-match semantics in O(covered pairs) instead of O(pairs x rules).
#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

#include <fmt/format.h>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/limits.hpp"
#include "apsolve/model_checks.hpp"
#include "binary_container.hpp"
#include "json_check.hpp"

namespace apsolve {

namespace {

using namespace format_detail;

constexpr std::uint32_t kNoRule = UINT32_MAX;
constexpr double kSumTolerance = kProbabilitySumTolerance;
constexpr std::uint64_t kStringBytes = sizeof(std::string);
constexpr std::uint64_t kIndexEntryBytes = 48;  // one hash node plus its bucket (estimate)

bool is_wildcard(const json& v) {
  return v.is_string() && v.get_ref<const std::string&>() == "*";
}

// An append-only array in fixed blocks: growing never copies (so never holds twice the
// entries), and drain_into hands the entries over block by block, freeing each behind it.
template <class T>
class Blocks {
public:
  static constexpr std::uint64_t kShift = 20, kBlock = 1ull << kShift;
  void push_back(T v) {
    if ((size_ & (kBlock - 1)) == 0) blocks_.emplace_back(new T[kBlock]);
    blocks_.back()[size_++ & (kBlock - 1)] = v;
  }
  const T& operator[](std::uint64_t i) const { return blocks_[i >> kShift][i & (kBlock - 1)]; }
  std::uint64_t size() const { return size_; }
  // What is in use: a block's untouched tail is never faulted in (new T[] leaves it alone).
  std::uint64_t bytes() const { return size_ * sizeof(T); }
  void drain_into(std::vector<T>& out) {
    for (std::uint64_t b = 0; b < blocks_.size(); ++b) {
      const std::uint64_t n = std::min(kBlock, size_ - b * kBlock);
      out.insert(out.end(), blocks_[b].get(), blocks_[b].get() + n);
      blocks_[b].reset();
    }
    blocks_.clear();
    size_ = 0;
  }

private:
  std::vector<std::unique_ptr<T[]>> blocks_;
  std::uint64_t size_ = 0;
};

struct FactorSpec {
  std::string name;
  std::uint32_t size = 0, persistence = 1;
  const json::array_t* names = nullptr;  // null: the file gave a count
  NameIndex index;
};

struct Successor {
  std::uint32_t state;
  double prob;
  std::uint64_t position;  // entry in the file's list, for the duplicate message
};

class ModelReader {
public:
  ModelReader(const json& doc, const std::string& file, const LoadOptions& options)
      : doc_(doc), check_(file),
        limit_(memory_limit_or_default(options.memory_limit)) {}
  Model read();
  // Streaming: each rule as the parser completes it (false: not yet possible, because a
  // required key comes after the rules; the rules then stay in the document), then finish().
  bool stream_rule(const json& rule, std::uint64_t index);
  Model finish();
  // Format, name, description, discount, states and factors only; `arrays` is what the
  // caller will allocate for the rest, counted with the names against the memory limit.
  Model header(std::uint64_t arrays);

private:
  void read_header();
  void read_states();
  void read_factors();
  void read_factor(std::uint32_t k, const json& f, const Ptr& at);
  void check_sizes();
  void read_top();
  void name_all();
  void read_initial();
  void read_labels();
  void read_rules();
  void begin_rules(std::uint64_t expected);
  void read_rule(std::uint32_t id, const json& rule, const Ptr& at);
  void read_next(const json& next, const Ptr& at, double& reward);
  void claim(std::uint32_t id, bool all_states, std::uint32_t state);
  void build();
  void build_mask();

  std::uint32_t state_ref(const json& ref, const Ptr& at) const;
  std::uint32_t value_ref(std::uint32_t k, const json& ref, const Ptr& at) const;
  double probability(const json& v, const Ptr& at) const;
  std::string unknown_state(const std::string& name) const;
  std::string factor_names() const;
  std::string pair_label(std::uint64_t row) const;
  std::string what() const {
    return fmt::format("loading {} ({} states x {} joint actions)", check_.file(), num_states_,
                       num_actions_);
  }

  const json& doc_;
  Checker check_;
  std::uint64_t limit_;
  const Ptr root_;
  Model m_;

  std::uint64_t num_states_ = 0, num_actions_ = 0, pairs_ = 0, base_bytes_ = 0;
  const json::array_t* state_names_ = nullptr;  // null: the file gave a count
  NameIndex state_index_;
  std::uint64_t state_name_heap_ = 0;
  std::vector<FactorSpec> factors_;
  Schedule schedule_;  // the joint actions' mixed-radix arithmetic

  std::vector<std::uint32_t> owner_;  // per pair: the first rule that matches it
  std::vector<std::uint32_t> open_;   // per state: pairs no rule has claimed yet
  std::uint64_t unclaimed_ = 0, nnz_ = 0;
  // Rule i's successors: rule_column_ and rule_prob_ [begin[i], begin[i+1]).
  std::vector<std::uint64_t> rule_begin_{0};
  Blocks<std::uint32_t> rule_column_;
  Blocks<double> rule_prob_;
  std::uint64_t next_check_ = 0;  // rule entries at which the memory guard runs again
  std::vector<double> rule_reward_;
  std::vector<bool> rule_null_;  // per rule: "next": null, its pairs are not available
  bool any_null_ = false;
  std::vector<Successor> scratch_;
  std::vector<std::uint32_t> digits_, wild_, counter_;
  bool streaming_ = false, declined_ = false, initial_done_ = false;
};

Model ModelReader::read() {
  read_top();
  check_sizes();
  name_all();
  read_initial();
  read_labels();
  read_rules();
  build();
  m_.check_consistency(kSumTolerance);  // guards the reader itself; never fails on valid input
  return std::move(m_);
}

Model ModelReader::header(std::uint64_t arrays) {
  read_top();
  std::uint64_t b = add_sat(mul_sat(num_states_, kStringBytes), state_name_heap_);
  for (const FactorSpec& f : factors_) b = add_sat(b, mul_sat(f.size, kStringBytes));
  check_memory(what(), add_sat(b, arrays), limit_);
  name_all();
  read_labels();
  return std::move(m_);
}

void ModelReader::read_top() {
  if (!doc_.is_object()) check_.fail(root_, "a model must be a JSON object, got " + describe(doc_));
  read_header();
  read_states();
  read_factors();
  pairs_ = num_states_ * num_actions_;  // S < 2^32 and A <= 2^31: no overflow
  if (pairs_ > kMaxPairs)
    check_.fail(root_, fmt::format("{} states x {} joint actions = {} (state, action) pairs exceed "
                                   "the limit of {}", num_states_, num_actions_, pairs_, kMaxPairs));
}

void ModelReader::name_all() {
  if (state_names_) {
    m_.states.reserve(num_states_);
    for (const json& name : *state_names_) m_.states.push_back(name.get<std::string>());
  } else {
    m_.states = index_names(num_states_);
  }
  for (const FactorSpec& f : factors_) {
    Factor factor{f.name, {}, f.persistence};
    if (f.names)
      for (const json& v : *f.names) factor.values.push_back(v.get<std::string>());
    else
      factor.values = index_names(f.size);
    m_.factors.push_back(std::move(factor));
  }
  m_.rebuild_schedule();
}

void ModelReader::read_header() {
  const Ptr at_format(root_, "format");
  const json& format = check_.need(doc_, "format", root_);
  if (!format.is_string() || format.get_ref<const std::string&>() != "fa-mdp/1")
    check_.fail(at_format, "format must be the string \"fa-mdp/1\", got " + describe(format));
  if (const json* name = check_.find(doc_, "name"))
    m_.name = check_.string(*name, Ptr(root_, "name"), "name");
  else
    m_.name = std::filesystem::path(check_.file()).stem().string();
  if (const json* text = check_.find(doc_, "description"))
    m_.description = check_.string(*text, Ptr(root_, "description"), "description");
  // No discount, or exactly 1: a model for undiscounted properties (discount stays 1).
  const Ptr at(root_, "discount");
  const json* discount = check_.find(doc_, "discount");
  const double g = discount ? check_.finite(*discount, at, "discount") : 1.0;
  m_.has_discount = g != 1.0;
  if (const std::string problem = discount_problem(g); m_.has_discount && !problem.empty())
    check_.fail(at, problem);
  m_.discount = g;
}

void ModelReader::read_states() {
  const Ptr at(root_, "states");
  const json& states = check_.need(doc_, "states", root_);
  if (states.is_number_integer()) {
    const auto n = non_negative(states);
    if (!n || *n == 0) check_.fail(at, "the number of states must be positive, got " + describe(states));
    // The figure says why at once: a name, a row and a reward per state at the very least.
    if (*n > kMaxStates)
      check_.fail(at, fmt::format("{} states exceed the limit of {} (state indices are 32-bit); "
                                  "they alone would need at least {}", *n, kMaxStates,
                                  format_bytes(mul_sat(*n, kStringBytes + 20 + 20))));
    num_states_ = *n;
    state_index_ = NameIndex::counted(*n);
    return;
  }
  if (!states.is_array())
    check_.fail(at, "states must be a positive integer or a list of state names, got " +
                        describe(states));
  const auto& list = states.get_ref<const json::array_t&>();
  if (list.empty()) check_.fail(at, "the state list is empty");
  if (list.size() > kMaxStates)
    check_.fail(at, fmt::format("{} states exceed the limit of {}", list.size(), kMaxStates));
  state_index_.reserve(list.size());
  for (std::uint64_t i = 0; i < list.size(); ++i) {
    const Ptr ai(at, i);
    const std::string& name = check_.string(list[i], ai, "a state name");
    if (name.empty()) check_.fail(ai, "a state name must not be empty");
    if (name == "*") check_.fail(ai, "\"*\" cannot be a state name: it is the wildcard");
    if (const auto prev = state_index_.add(name, static_cast<std::uint32_t>(i)))
      check_.fail(ai, fmt::format("duplicate state name {} (also state {})", quote(name), *prev));
    if (name.size() > 15) state_name_heap_ += name.size() + 1;  // beyond the SSO buffer
  }
  num_states_ = list.size();
  state_names_ = &list;
}

void ModelReader::read_factors() {
  const Ptr at(root_, "factors");
  const auto& list = check_.list(check_.need(doc_, "factors", root_), at, "factors");
  if (list.empty()) check_.fail(at, "at least one action factor is required");
  if (list.size() > kMaxFactors)
    check_.fail(at, fmt::format("{} factors exceed the limit of {}", list.size(), kMaxFactors));
  factors_.resize(list.size());
  for (std::uint32_t k = 0; k < list.size(); ++k) {
    const Ptr ak(at, k);
    read_factor(k, list[k], ak);
  }
  std::vector<std::uint32_t> sizes, persistence;
  for (const FactorSpec& f : factors_) sizes.push_back(f.size), persistence.push_back(f.persistence);
  try {
    schedule_ = Schedule(sizes, persistence);
  } catch (const std::invalid_argument& e) {
    check_.fail(at, e.what());
  }
  num_actions_ = schedule_.num_actions();
  digits_.assign(factors_.size(), 0);
}

void ModelReader::read_factor(std::uint32_t k, const json& f, const Ptr& at) {
  check_.object(f, at, "a factor");
  check_.only_keys(f, at, {"name", "values", "persistence"}, "a factor");
  FactorSpec& spec = factors_[k];
  const Ptr at_name(at, "name");
  const json* name = check_.find(f, "name");
  spec.name = name ? check_.string(*name, at_name, "a factor name") : fmt::format("a{}", k + 1);
  if (spec.name.empty()) check_.fail(at_name, "a factor name must not be empty");
  for (std::uint32_t j = 0; j < k; ++j)
    if (factors_[j].name == spec.name)
      check_.fail(name ? at_name : at,
                  fmt::format("duplicate factor name {} (also factor {})", quote(spec.name), j));

  const Ptr av(at, "values");
  const json& values = check_.need(f, "values", at);
  if (values.is_number_integer()) {
    const auto n = non_negative(values);
    if (!n || *n == 0) check_.fail(av, "a factor needs at least one value, got " + describe(values));
    if (*n > kMaxActions)
      check_.fail(av, fmt::format("{} values exceed the joint action limit of {}", *n, kMaxActions));
    spec.size = static_cast<std::uint32_t>(*n);
    spec.index = NameIndex::counted(*n);
  } else if (values.is_array()) {
    const auto& list = values.get_ref<const json::array_t&>();
    if (list.empty()) check_.fail(av, "a factor needs at least one value, got an empty list");
    if (list.size() > kMaxActions)
      check_.fail(av, fmt::format("{} values exceed the joint action limit of {}", list.size(),
                                  kMaxActions));
    spec.index.reserve(list.size());
    for (std::uint32_t j = 0; j < list.size(); ++j) {
      const Ptr aj(av, j);
      const std::string& v = check_.string(list[j], aj, "a value name");
      if (v.empty()) check_.fail(aj, "a value name must not be empty");
      if (v == "*") check_.fail(aj, "\"*\" cannot be a value name: it is the wildcard");
      if (const auto prev = spec.index.add(v, j))
        check_.fail(aj, fmt::format("duplicate value name {} (also value {})", quote(v), *prev));
    }
    spec.size = static_cast<std::uint32_t>(list.size());
    spec.names = &list;
  } else {
    check_.fail(av, "values must be a positive integer or a list of value names, got " +
                        describe(values));
  }
  if (const json* c = check_.find(f, "persistence"))
    spec.persistence = static_cast<std::uint32_t>(
        check_.integer(*c, Ptr(at, "persistence"), "persistence", 1, kMaxPeriod));
}

void ModelReader::check_sizes() {
  const std::uint64_t S = num_states_;
  // Everything the model and the reader hold before the successor counts are known.
  std::uint64_t b = add_sat(mul_sat(S, kStringBytes), state_name_heap_);
  if (state_names_) b = add_sat(b, mul_sat(S, kIndexEntryBytes));
  for (const FactorSpec& f : factors_)
    b = add_sat(b, mul_sat(f.size, kStringBytes + (f.names ? kIndexEntryBytes : 0)));
  b = add_sat(b, mul_sat(pairs_, 4 + 8 + 8));  // owner_, row_start, reward
  b = add_sat(b, mul_sat(S, 4 + 8 + 8));       // open_, group_start, initial
  base_bytes_ = b;
  check_memory(what(), base_bytes_, limit_);
}

void ModelReader::read_initial() {
  m_.initial.assign(num_states_, 0.0);
  const json* initial = check_.find(doc_, "initial");
  if (!initial) {
    m_.initial[0] = 1.0;
    return;
  }
  const Ptr at(root_, "initial");
  check_.object(*initial, at, "initial (an object state -> probability)");
  double sum = 0.0;
  for (const auto& [key, value] : initial->get_ref<const json::object_t&>()) {
    const Ptr ak(at, key);
    const auto s = state_index_.find(key);
    if (!s) check_.fail(ak, unknown_state(key));
    m_.initial[*s] = probability(value, ak);
    sum += m_.initial[*s];
  }
  if (const std::string problem = probability_sum_problem(sum, "the initial probabilities");
      !problem.empty())
    check_.fail(at, problem);
}

// labels: name -> list of state references; each list is kept ascending and distinct.
void ModelReader::read_labels() {
  m_.labels.clear();
  const json* labels = check_.find(doc_, "labels");
  if (!labels) return;
  const Ptr at(root_, "labels");
  check_.object(*labels, at, "labels (an object label name -> list of states)");
  for (const auto& [name, states] : labels->get_ref<const json::object_t&>()) {
    const Ptr an(at, name);
    if (const std::string problem = label_name_problem(name); !problem.empty()) check_.fail(an, problem);
    const auto& list = check_.list(states, an, "a label's states");
    Label label{name, {}};
    label.states.reserve(list.size());
    for (std::uint64_t i = 0; i < list.size(); ++i) {
      const Ptr ai(an, i);
      if (is_wildcard(list[i])) check_.fail(ai, "a label lists states, not \"*\"");
      label.states.push_back(state_ref(list[i], ai));
    }
    std::sort(label.states.begin(), label.states.end());
    label.states.erase(std::unique(label.states.begin(), label.states.end()), label.states.end());
    m_.labels.push_back(std::move(label));
  }
}

void ModelReader::begin_rules(std::uint64_t expected) {
  owner_.assign(pairs_, kNoRule);
  open_.assign(num_states_, static_cast<std::uint32_t>(num_actions_));
  unclaimed_ = pairs_;
  rule_begin_.reserve(expected + 1);
  rule_reward_.reserve(expected);
}

bool ModelReader::stream_rule(const json& rule, std::uint64_t index) {
  if (!streaming_) {
    if (declined_ || index != 0 || !doc_.is_object()) return false;
    for (const char* key : {"format", "states", "factors"})
      if (!doc_.contains(key)) {
        declined_ = true;
        return false;
      }
    read_top();
    check_sizes();
    name_all();
    if (doc_.contains("initial")) read_initial(), initial_done_ = true;
    begin_rules(std::min<std::uint64_t>(pairs_, 1u << 20));
    streaming_ = true;
  }
  const Ptr at(root_, "transitions");
  if (index >= kNoRule - 1)
    check_.fail(at, fmt::format("more than {} rules exceed the limit", kNoRule - 1));
  const Ptr ai(at, index);
  read_rule(static_cast<std::uint32_t>(index), rule, ai);
  return true;
}

Model ModelReader::finish() {
  if (!streaming_) return read();
  read_header();  // again: name, description and discount may follow the rules
  if (!initial_done_) read_initial();
  read_labels();
  build();
  m_.check_consistency(kSumTolerance);
  return std::move(m_);
}

void ModelReader::read_rules() {
  const Ptr at(root_, "transitions");
  const auto& rules = check_.list(check_.need(doc_, "transitions", root_), at, "transitions");
  if (rules.size() >= kNoRule)
    check_.fail(at, fmt::format("{} rules exceed the limit of {}", rules.size(), kNoRule - 1));
  begin_rules(rules.size());
  for (std::uint32_t i = 0; i < rules.size(); ++i) {
    const Ptr ai(at, i);
    read_rule(i, rules[i], ai);
  }
}

void ModelReader::read_rule(std::uint32_t id, const json& rule, const Ptr& at) {
  check_.object(rule, at, "a rule");
  check_.only_keys(rule, at, {"state", "action", "next", "reward"}, "a rule");

  const Ptr at_state(at, "state");
  const json& state = check_.need(rule, "state", at);
  const bool all_states = is_wildcard(state);
  const std::uint32_t s = all_states ? 0 : state_ref(state, at_state);

  const Ptr at_action(at, "action");
  const json& action = check_.need(rule, "action", at);
  wild_.clear();
  if (is_wildcard(action)) {
    for (std::uint32_t k = 0; k < factors_.size(); ++k) wild_.push_back(k), digits_[k] = 0;
  } else if (action.is_array()) {
    const auto& list = action.get_ref<const json::array_t&>();
    if (list.size() != factors_.size())
      check_.fail(at_action, fmt::format("action has {} entries but the model has {} factors ({})",
                                         list.size(), factors_.size(), factor_names()));
    for (std::uint32_t k = 0; k < list.size(); ++k) {
      const Ptr ak(at_action, k);
      if (is_wildcard(list[k])) wild_.push_back(k), digits_[k] = 0;
      else digits_[k] = value_ref(k, list[k], ak);
    }
  } else {
    check_.fail(at_action, fmt::format("action must be \"*\" or a list with one entry per factor "
                                       "({}), got {}", factor_names(), describe(action)));
  }

  const Ptr at_reward(at, "reward");
  double reward = 0.0;
  if (const json* r = check_.find(rule, "reward")) reward = check_.finite(*r, at_reward, "reward");
  const Ptr at_next(at, "next");
  const json& next = check_.need(rule, "next", at);
  const bool unavailable = next.is_null();
  if (unavailable) {  // contract: the matched pairs are not available; no successors, no reward
    if (check_.find(rule, "reward"))
      check_.fail(at_reward, "a rule with \"next\": null makes its pairs unavailable and takes no reward");
    any_null_ = true;
  } else {
    read_next(next, at_next, reward);
  }
  if (!std::isfinite(reward)) check_.fail(at_next, "the expected reward of this rule overflows");
  rule_reward_.push_back(reward);
  rule_null_.push_back(unavailable);
  rule_begin_.push_back(rule_column_.size());
  if (rule_column_.size() >= next_check_) {  // the rules are held outside the document
    next_check_ = rule_column_.size() + Blocks<double>::kBlock;
    std::uint64_t b = add_sat(base_bytes_, rule_column_.bytes() + rule_prob_.bytes());
    b = add_sat(b, mul_sat(rule_reward_.capacity() + rule_begin_.capacity(), 8));
    check_memory(what(), b, limit_);
  }
  if (unclaimed_ > 0) claim(id, all_states, s);
}

void ModelReader::read_next(const json& next, const Ptr& at, double& reward) {
  scratch_.clear();
  if (next.is_object()) {
    for (const auto& [key, value] : next.get_ref<const json::object_t&>()) {
      const Ptr ak(at, key);
      const auto s = state_index_.find(key);
      if (!s) check_.fail(ak, unknown_state(key));
      scratch_.push_back({*s, probability(value, ak), scratch_.size()});
    }
  } else if (next.is_array()) {
    const auto& list = next.get_ref<const json::array_t&>();
    for (std::uint64_t j = 0; j < list.size(); ++j) {
      const Ptr aj(at, j);
      const json& entry = list[j];
      check_.object(entry, aj, "a successor");
      check_.only_keys(entry, aj, {"state", "prob", "reward"}, "a successor");
      const Ptr aj_state(aj, "state"), aj_prob(aj, "prob"), aj_reward(aj, "reward");
      const json& ref = check_.need(entry, "state", aj);
      if (is_wildcard(ref)) check_.fail(aj_state, "a successor must be one state, not \"*\"");
      const std::uint32_t s = state_ref(ref, aj_state);
      const double p = probability(check_.need(entry, "prob", aj), aj_prob);
      // Only entries that carry a reward add to it: R + 0.0 would turn R = -0.0 into +0.0.
      if (const json* r = check_.find(entry, "reward"))
        reward += p * check_.finite(*r, aj_reward, "reward");
      scratch_.push_back({s, p, j});
    }
  } else {
    check_.fail(at, "next must be an object state -> probability or a list of "
                    "{\"state\", \"prob\", \"reward\"} objects, got " + describe(next));
  }
  if (scratch_.empty()) check_.fail(at, "next lists no successor state");
  std::sort(scratch_.begin(), scratch_.end(), [](const Successor& a, const Successor& b) {
    return a.state != b.state ? a.state < b.state : a.position < b.position;
  });
  // Summed in state order, the order of the CSR row, so check_consistency agrees exactly.
  double sum = 0.0;
  for (std::size_t i = 0; i < scratch_.size(); ++i) {
    if (i > 0 && scratch_[i].state == scratch_[i - 1].state)
      check_.fail(Ptr(at, scratch_[i].position),
                  duplicate_successor_problem(quote(m_.states[scratch_[i].state]), "this rule",
                                              scratch_[i - 1].position));
    sum += scratch_[i].prob;
    rule_column_.push_back(scratch_[i].state);
    rule_prob_.push_back(scratch_[i].prob);
  }
  if (const std::string problem = probability_sum_problem(sum, "the probabilities"); !problem.empty())
    check_.fail(at, problem);
}

void ModelReader::claim(std::uint32_t id, bool all_states, std::uint32_t state) {
  const std::uint64_t A = num_actions_, count = rule_begin_[id + 1] - rule_begin_[id];
  const std::uint64_t base = schedule_.encode(digits_);
  auto visit = [&](std::uint64_t row, std::uint32_t s) {
    if (owner_[row] != kNoRule) return;
    owner_[row] = id;
    --open_[s];
    --unclaimed_;
    nnz_ += count;
  };
  auto claim_state = [&](std::uint32_t s) {
    if (open_[s] == 0) return;
    const std::uint64_t row0 = std::uint64_t{s} * A;
    if (wild_.empty()) return visit(row0 + base, s);
    if (wild_.size() == factors_.size()) {
      for (std::uint64_t a = 0; a < A; ++a) visit(row0 + a, s);
      return;
    }
    // Odometer over the wildcard factors, last one fastest.
    counter_.assign(wild_.size(), 0);
    std::uint64_t a = base;
    for (bool more = true; more;) {
      visit(row0 + a, s);
      more = false;
      for (std::size_t w = wild_.size(); w-- > 0;) {
        const std::uint32_t k = wild_[w];
        a += schedule_.stride(k);
        if (++counter_[w] < factors_[k].size) { more = true; break; }
        a -= std::uint64_t{schedule_.stride(k)} * factors_[k].size;
        counter_[w] = 0;
      }
    }
  };
  if (!all_states) return claim_state(state);
  for (std::uint64_t s = 0; s < num_states_ && unclaimed_ > 0; ++s)
    claim_state(static_cast<std::uint32_t>(s));
}

void ModelReader::build() {
  if (unclaimed_ > 0) {
    const auto row = static_cast<std::uint64_t>(
        std::find(owner_.begin(), owner_.end(), kNoRule) - owner_.begin());
    check_.fail(Ptr(root_, "transitions"),
                fmt::format("no rule matches {} ({} of the {} (state, action) pairs are not "
                            "covered; a last rule {{\"state\": \"*\", \"action\": \"*\", ...}} "
                            "would cover the rest)",
                            pair_label(row), unclaimed_, pairs_));
  }
  // One rule per pair in row order (what write_model writes): the rules are the CSR already,
  // and move into it block by block.
  bool in_order = rule_reward_.size() == pairs_;
  for (std::uint64_t r = 0; r < pairs_ && in_order; ++r) in_order = owner_[r] == r;
  const std::uint64_t rules = in_order ? std::min(nnz_, 2 * Blocks<double>::kBlock) * 12  // in flight
                                       : add_sat(rule_column_.bytes(), rule_prob_.bytes());
  std::uint64_t b = add_sat(base_bytes_, mul_sat(nnz_, 4 + 8));
  b = add_sat(b, add_sat(rules, mul_sat(rule_reward_.capacity() + rule_begin_.capacity(), 8)));
  check_memory(what(), b, limit_);

  const std::uint64_t A = num_actions_;
  build_mask();
  if (in_order) {
    TransitionMatrix::Arrays P;
    P.group_start.resize(num_states_ + 1);
    for (std::uint64_t s = 0; s <= num_states_; ++s) P.group_start[s] = s * A;
    P.row_start = std::move(rule_begin_);
    P.column.reserve(nnz_);
    rule_column_.drain_into(P.column);
    P.value.reserve(nnz_);
    rule_prob_.drain_into(P.value);
    m_.reward = std::move(rule_reward_);
    P.row_start.shrink_to_fit();  // grown by doubling while the rules streamed in
    m_.transitions = TransitionMatrix::from_checked_arrays(std::move(P));  // the rules were checked
    m_.reward.shrink_to_fit();
    return;
  }
  TransitionBuilder builder;
  builder.reserve(num_states_, pairs_, nnz_);
  m_.reward.resize(pairs_);
  for (std::uint64_t s = 0, row = 0; s < num_states_; ++s) {
    for (std::uint64_t a = 0; a < A; ++a, ++row) {
      const std::uint32_t id = owner_[row];
      for (std::uint64_t j = rule_begin_[id]; j < rule_begin_[id + 1]; ++j)
        builder.add_entry(rule_column_[j], rule_prob_[j]);
      builder.end_row();
      m_.reward[row] = rule_reward_[id];
    }
    builder.end_state();
  }
  m_.transitions = builder.finish_checked();  // the rules were checked as they streamed in
}

// The pairs whose first matching rule has "next": null; each state keeps one available pair.
void ModelReader::build_mask() {
  if (!any_null_) return;
  const std::uint64_t A = num_actions_;
  m_.available.assign(pairs_, true);
  bool masked = false;
  for (std::uint64_t r = 0; r < pairs_; ++r)
    if (rule_null_[owner_[r]]) m_.available[r] = false, masked = true;
  if (!masked) return m_.available.clear();  // the null rules matched no pair first
  for (std::uint64_t s = 0; s < num_states_; ++s) {
    bool any = false;
    for (std::uint64_t a = 0; a < A && !any; ++a) any = m_.available[s * A + a];
    if (!any)
      check_.fail(Ptr(Ptr(root_, "transitions"), owner_[s * A]),
                  fmt::format("state {} has no available joint action: every pair of it is matched first by a rule "
                              "with \"next\": null (this one matches {}); every state keeps at least one",
                              quote(m_.states[s]), pair_label(s * A)));
  }
}

std::uint32_t ModelReader::state_ref(const json& ref, const Ptr& at) const {
  if (ref.is_number_integer()) {
    const auto i = non_negative(ref);
    if (i && *i < num_states_) return static_cast<std::uint32_t>(*i);
    check_.fail(at, state_index_problem(ref.dump(), num_states_));
  }
  if (ref.is_string()) {
    const auto& name = ref.get_ref<const std::string&>();
    if (const auto s = state_index_.find(name)) return *s;
    check_.fail(at, unknown_state(name));
  }
  check_.fail(at, "a state reference must be an integer index or a state name, got " +
                      describe(ref));
}

std::uint32_t ModelReader::value_ref(std::uint32_t k, const json& ref, const Ptr& at) const {
  const FactorSpec& f = factors_[k];
  if (ref.is_number_integer()) {
    const auto i = non_negative(ref);
    if (i && *i < f.size) return static_cast<std::uint32_t>(*i);
    check_.fail(at, fmt::format("value index {} is out of range for factor {}: it has {} values "
                                "(indices 0 to {})", ref.dump(), quote(f.name), f.size, f.size - 1));
  }
  if (ref.is_string()) {
    const auto& name = ref.get_ref<const std::string&>();
    if (const auto v = f.index.find(name)) return *v;
    std::string hint;
    if (!f.names) hint = fmt::format(" (its values are named \"0\" to \"{}\")", f.size - 1);
    check_.fail(at, fmt::format("unknown value name {} for factor {}{}", quote(name),
                                quote(f.name), hint));
  }
  check_.fail(at, "an action entry must be a value index (integer), a value name (string) or "
                  "\"*\", got " + describe(ref));
}

double ModelReader::probability(const json& v, const Ptr& at) const {
  const double p = check_.finite(v, at, "a probability");
  if (const std::string problem = probability_problem(p); !problem.empty()) check_.fail(at, problem);
  return p;
}

std::string ModelReader::unknown_state(const std::string& name) const {
  if (name == "*") return "\"*\" (every state) is not allowed here; name one state";
  if (state_names_) return "unknown state name " + quote(name);
  return fmt::format("unknown state name {} (the states are named \"0\" to \"{}\")", quote(name),
                     num_states_ - 1);
}

std::string ModelReader::factor_names() const {
  std::string out;
  for (const FactorSpec& f : factors_) out += (out.empty() ? "" : ", ") + f.name;
  return out;
}

std::string ModelReader::pair_label(std::uint64_t row) const {
  const auto s = static_cast<std::uint32_t>(row / num_actions_);
  const auto a = static_cast<std::uint32_t>(row % num_actions_);
  std::string action;
  for (std::uint32_t k = 0; k < m_.factors.size(); ++k)
    action += fmt::format("{}{}={}", k ? ", " : "", m_.factors[k].name,
                          m_.factors[k].values[m_.schedule.digit(a, k)]);
  return fmt::format("state {} with action ({})", quote(m_.states[s]), action);
}

}  // namespace

Model model_from_json(const nlohmann::json& doc, const std::string& file,
                      const LoadOptions& options) {
  return ModelReader(doc, file, options).read();
}

namespace format_detail {
Model model_header_from_json(const json& doc, const std::string& file, const LoadOptions& options,
                             std::uint64_t arrays) {
  return ModelReader(doc, file, options).header(arrays);
}
}  // namespace format_detail

// Streams: the rules are read as the parser completes each one and are not kept, so the
// document held is the header alone (unless a required key follows the rules).
Model load_model(const std::filesystem::path& path, const LoadOptions& options) {
  if (encoding_for(path) == Encoding::binary) return load_binary_model(path, options);
  json doc;
  ModelReader reader(doc, path == "-" ? "<stdin>" : path.string(), options);
  const ElementStream rules{
      [](const std::string& pointer, bool array) {
        return pointer == "/transitions" && array ? std::optional<std::uint64_t>(0) : std::nullopt;
      },
      [&](const json&, std::uint64_t, json& rule, std::uint64_t i, const std::string&) {
        return reader.stream_rule(rule, i);
      },
      false,
      {}};  // rules are objects: no rows
  stream_document(path, options.memory_limit, doc, rules, options.stop);
  return reader.finish();
}

}  // namespace apsolve
