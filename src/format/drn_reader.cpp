// Storm's DRN ("direct encoding", docs/formats.md): a header of `@` lines, then after `@model`
// one `state N [rewards] labels` line per state, each followed by its `action NAME [rewards]`
// lines and their `target : probability` lines; read line by line into the CSR.
#include <algorithm>
#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "explicit_lines.hpp"

namespace apsolve::explicit_detail {
namespace {

std::string_view trim(std::string_view t) {
  while (!t.empty() && (t.front() == ' ' || t.front() == '\t')) t.remove_prefix(1);
  while (!t.empty() && (t.back() == ' ' || t.back() == '\t')) t.remove_suffix(1);
  return t;
}

// The text after token k of the current line.
std::string_view after(const Lines& in, std::size_t k) {
  const std::string& text = in.text();
  const auto end = static_cast<std::size_t>(in.tok[k].data() + in.tok[k].size() - text.data());
  return std::string_view(text).substr(end);
}

class DrnReader {
public:
  DrnReader(const fs::path& path, std::string reward_model, std::uint64_t limit)
      : in_(path), chosen_(std::move(reward_model)), rows_(limit) {}
  Model read();

private:
  void header();
  std::string_view rewards(std::string_view rest, double& value);  // `[r1, r2, ...]`: the chosen one
  void state_line();
  void action_line();
  void transition_line();
  void close_row();
  void close_state();

  Lines in_;
  std::string chosen_;
  ChoiceRows rows_;
  ChoiceNames names_;
  bool mdp_ = true;
  std::uint64_t states_ = 0, states_line_ = 0, choices_declared_ = 0, choices_line_ = 0;
  std::vector<std::string> reward_names_;
  std::size_t reward_ = 0;  // index of the chosen reward model; reward_names_.size(): none
  // The state being read: its index, its reward, its choices so far, the open choice's reward.
  std::uint64_t state_ = 0, state_line_ = 0, choices_ = 0;
  bool in_state_ = false, open_ = false;
  double state_reward_ = 0, action_reward_ = 0;
  std::vector<double> rewards_;  // R, one per choice
  std::vector<Label> labels_;
  std::unordered_map<std::string, std::size_t> label_index_;
};

void DrnReader::header() {
  bool type = false, parameters = false;
  for (;;) {
    if (!in_.next(true)) in_.fail("the file ends before `@model`");
    const std::string_view key = in_.tok[0];
    if (key.starts_with("//")) continue;
    if (key == "@type:") {
      in_.columns(2, 2, "@type: MDP");
      if (type) in_.fail("@type is declared twice");
      if (in_.tok[1] != "MDP" && in_.tok[1] != "DTMC")
        in_.fail(fmt::format("the model type {} is not supported (MDP and DTMC are)", in_.tok[1]));
      mdp_ = in_.tok[1] == "MDP";
      type = true;
    } else if (key == "@parameters") {
      if (!in_.next(true, true) || !in_.tok.empty())
        in_.fail("parametric models are not supported (the line after @parameters must be empty)");
      parameters = true;
    } else if (key == "@placeholders") {
      in_.fail("placeholders ($name values) are not supported");
    } else if (key == "@reward_models") {
      if (!in_.next(true, true)) in_.fail("the file ends after @reward_models");
      for (std::string_view t : in_.tok) reward_names_.emplace_back(t);
    } else if (key == "@nr_states" || key == "@nr_choices") {
      const bool states = key == "@nr_states";
      if (!in_.next()) in_.fail(fmt::format("the file ends after {}", key));
      in_.columns(1, 1, "a count");
      const std::uint64_t n = in_.index(in_.tok[0], states ? "the number of states" : "the number of choices");
      if (states && (n == 0 || n > kMaxStates)) in_.fail(fmt::format("the number of states must be in [1, {}]", kMaxStates));
      (states ? states_ : choices_declared_) = n;
      (states ? states_line_ : choices_line_) = in_.line();
    } else if (key == "@model") {
      break;
    } else {
      in_.fail(fmt::format("expected @type, @parameters, @reward_models, @nr_states, @nr_choices or @model, found \"{}\"",
                           key));
    }
  }
  if (!type) in_.fail("@model comes before @type");
  if (!parameters) in_.fail("@model comes before @parameters");
  if (states_ == 0) in_.fail("@model comes before @nr_states");
  reward_ = reward_names_.size();
  if (!chosen_.empty()) {
    for (std::size_t k = 0; k < reward_names_.size(); ++k)
      if (reward_names_[k] == chosen_) reward_ = k;
    if (reward_ == reward_names_.size())
      throw InputError(in_.file(), "", fmt::format("no reward model \"{}\" (@reward_models declares: {})", chosen_,
                                                   fmt::join(reward_names_, ", ")));
  } else if (reward_names_.size() == 1) {
    reward_ = 0;
  } else if (reward_names_.size() > 1) {
    throw InputError(in_.file(), "", fmt::format("@reward_models declares {} reward models ({}): choose one (--reward-model)",
                                                 reward_names_.size(), fmt::join(reward_names_, ", ")));
  }
}

std::string_view DrnReader::rewards(std::string_view rest, double& value) {
  rest = trim(rest);
  value = 0;
  if (!rest.starts_with('[')) return rest;
  const std::size_t close = rest.find(']');
  if (close == std::string_view::npos) in_.fail("a reward list `[` has no `]`");
  std::string_view list = rest.substr(1, close - 1);
  std::size_t count = 0;
  for (;;) {
    const std::size_t comma = list.find(',');
    const double v = in_.number(trim(list.substr(0, comma)), "a reward");
    check_reward(in_, v);
    if (count == reward_) value = v;
    ++count;
    if (comma == std::string_view::npos) break;
    list.remove_prefix(comma + 1);
  }
  if (count != reward_names_.size())
    in_.fail(fmt::format("{} reward(s) where @reward_models declares {}", count, reward_names_.size()));
  return rest.substr(close + 1);
}

void DrnReader::close_row() {
  if (!open_) return;
  rows_.close_row(in_, state_, choices_ - 1);
  rewards_.push_back(state_reward_ + action_reward_);
  open_ = false;
}

void DrnReader::close_state() {
  close_row();
  if (choices_ == 0) in_.fail_at(state_line_, fmt::format("state {} has no choices (no `action` line follows it)", state_));
  if (!mdp_ && choices_ != 1) in_.fail_at(state_line_, fmt::format("state {} of a DTMC has {} choices", state_, choices_));
  rows_.end_state(in_, state_, choices_);  // a state may have fewer choices than others
}

void DrnReader::state_line() {
  in_.columns(2, SIZE_MAX, "state N [rewards] labels");
  const std::uint64_t s = in_.index(in_.tok[1], "the state");
  const std::uint64_t expected = in_state_ ? state_ + 1 : 0;
  if (s != expected) in_.fail(fmt::format("state {} where state {} comes next: the states are listed in order", s, expected));
  if (s >= states_) in_.fail(state_index_problem(std::to_string(s), states_));
  if (in_state_) close_state();
  in_state_ = true;
  state_ = s;
  state_line_ = in_.line();
  choices_ = 0;
  std::string_view rest = trim(rewards(after(in_, 1), state_reward_));
  while (!rest.empty()) {  // labels, each bare or "quoted"
    std::string_view name;
    if (rest.front() == '"') {
      const std::size_t close = rest.find('"', 1);
      if (close == std::string_view::npos) in_.fail("a quoted label has no closing `\"`");
      name = rest.substr(1, close - 1);
      rest.remove_prefix(close + 1);
    } else {
      std::size_t end = 0;
      while (end < rest.size() && rest[end] != ' ' && rest[end] != '\t') ++end;
      name = rest.substr(0, end);
      rest.remove_prefix(end);
    }
    rest = trim(rest);
    if (const std::string p = label_name_problem(name); !p.empty()) in_.fail(p);
    auto [it, fresh] = label_index_.emplace(std::string(name), labels_.size());
    if (fresh) labels_.push_back({std::string(name), {}});
    std::vector<std::uint32_t>& members = labels_[it->second].states;
    if (members.empty() || members.back() != s) members.push_back(static_cast<std::uint32_t>(s));
  }
}

void DrnReader::action_line() {
  if (!in_state_) in_.fail("an `action` line before the first `state` line");
  in_.columns(2, SIZE_MAX, "action NAME [rewards]");
  close_row();
  const std::string_view name = in_.tok[1];
  if (name == "__NOLABEL__") names_.unnamed();
  else names_.see(state_, choices_, name);
  if (!trim(rewards(after(in_, 1), action_reward_)).empty()) in_.fail("unexpected text after the action's rewards");
  ++choices_;
  open_ = true;
}

void DrnReader::transition_line() {
  if (!open_) in_.fail("a transition before its state's first `action` line");
  std::string joined;
  for (std::string_view t : in_.tok) joined += t;
  const std::size_t colon = joined.find(':');
  if (colon == std::string::npos) in_.fail(fmt::format("expected `target : probability`, found \"{}\"", trim(in_.text())));
  const std::string_view text(joined);
  const std::uint64_t t = in_.index(text.substr(0, colon), "the target state");
  const double p = in_.number(text.substr(colon + 1), "the probability");
  if (t >= states_) in_.fail(state_index_problem(std::to_string(t), states_));
  if (const std::string problem = probability_problem(p); !problem.empty()) in_.fail(problem);
  rows_.add(static_cast<std::uint32_t>(t), p, in_.line());
}

Model DrnReader::read() {
  header();
  const std::uint64_t cap = 1u << 24;  // a lying header must not reserve memory
  rows_.builder.reserve(std::min(states_, cap), std::min(choices_declared_, cap), 0);
  while (in_.next(true)) {
    const std::string_view key = in_.tok[0];
    if (key.starts_with("//")) continue;
    if (key == "state") state_line();
    else if (key == "action") action_line();
    else transition_line();
  }
  if (!in_state_) in_.fail("@model lists no state");
  close_state();
  if (state_ + 1 != states_)
    in_.fail_at(states_line_, fmt::format("@nr_states declares {} states but the file lists {}", states_, state_ + 1));
  if (choices_line_ && rows_.rows != choices_declared_)
    in_.fail_at(choices_line_, fmt::format("@nr_choices declares {} choices but the file lists {}", choices_declared_,
                                           rows_.rows));
  Model m;
  m.factors = {Factor{"action", names_.values(rows_.finish(m, &rewards_)), 1}};
  m.states = index_names(states_);
  m.reward = std::move(rewards_);
  std::sort(labels_.begin(), labels_.end(), [](const Label& a, const Label& b) { return a.name < b.name; });
  m.labels = std::move(labels_);
  return m;
}

}  // namespace

bool looks_like_drn(const fs::path& path) {
  Lines in(path);
  return in.next(true) && (in.tok[0].starts_with("//") || in.tok[0].starts_with('@'));
}

Model load_drn(const fs::path& path, const std::string& reward_model, std::uint64_t memory_limit) {
  return DrnReader(path, reward_model, memory_limit).read();
}

}  // namespace apsolve::explicit_detail
