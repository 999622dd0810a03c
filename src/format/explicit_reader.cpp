// PRISM's and Storm's explicit files (apsolve/explicit.hpp), read line by line.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "apsolve/errors.hpp"
#include "apsolve/explicit.hpp"
#include "apsolve/limits.hpp"
#include "apsolve/model_checks.hpp"
#include "explicit_lines.hpp"

namespace apsolve {
namespace {

namespace fs = std::filesystem;
using explicit_detail::Lines;
using explicit_detail::is_gzip;
using explicit_detail::kMaxStates;
using explicit_detail::ChoiceRows;
using explicit_detail::ChoiceNames;
using explicit_detail::check_reward;

// The transition file into the CSR, one choice's entries buffered at a time.
class TraReader {
public:
  TraReader(const fs::path& path, std::uint64_t memory_limit) : in_(path), rows_(memory_limit) {}
  void read(Model& m);
  bool storm = false, mdp = true;

private:
  void close_row() {
    rows_.close_row(in_, state_, choice_);
    open_ = false;
  }
  void close_state(std::uint64_t next);
  Lines in_;
  ChoiceRows rows_;
  ChoiceNames names_;
  std::uint64_t state_ = 0, choice_ = 0, choices_ = 0, max_target_ = 0;
  bool open_ = false;                 // a row is being read
};

// Ends state_ (its choices_ rows read); a state may have fewer choices than others.
void TraReader::close_state(std::uint64_t next) {
  if (open_) close_row();
  if (choices_ == 0) in_.fail(fmt::format("state {} has no choices (no line starts with it)", state_));
  rows_.end_state(in_, state_, choices_);
  if (state_ + 1 < next) in_.fail(fmt::format("state {} has no choices (no line starts with it)", state_ + 1));
  state_ = next;
  choices_ = 0;
}

void TraReader::read(Model& m) {
  if (!in_.next()) in_.fail("the file is empty (expected a header)");
  std::uint64_t declared_states = 0, declared_choices = 0, declared_nnz = 0;
  const bool header = !(in_.tok.size() == 1 && (in_.tok[0] == "mdp" || in_.tok[0] == "dtmc"));
  if (!header) {
    storm = true;
    mdp = in_.tok[0] == "mdp";
  } else {
    if (in_.tok.size() != 2 && in_.tok.size() != 3)
      in_.fail("expected a header `states choices transitions` or `states transitions` (PRISM), or `mdp` or "
               "`dtmc` (Storm)");
    mdp = in_.tok.size() == 3;
    declared_states = in_.index(in_.tok[0], "the number of states");
    declared_nnz = in_.index(in_.tok.back(), "the number of transitions");
    declared_choices = mdp ? in_.index(in_.tok[1], "the number of choices") : declared_states;
    if (declared_states == 0 || declared_states > kMaxStates)
      in_.fail(fmt::format("the number of states must be in [1, {}]", kMaxStates));
    const std::uint64_t cap = 1u << 24;  // a lying header must not reserve memory
    rows_.builder.reserve(std::min(declared_states, cap), std::min(declared_choices, cap), std::min(declared_nnz, cap));
  }
  const std::size_t fields = mdp ? 4 : 3;
  const std::string_view form = mdp ? "state choice target probability [action]" : "state target probability [action]";
  std::uint64_t last_line = in_.line();
  while (in_.next()) {
    last_line = in_.line();
    in_.columns(fields, fields + 1, form);
    const std::uint64_t s = in_.index(in_.tok[0], "the state");
    const std::uint64_t c = mdp ? in_.index(in_.tok[1], "the choice") : 0;
    const std::uint64_t t = in_.index(in_.tok[fields - 2], "the target state");
    const double p = in_.number(in_.tok[fields - 1], "the probability");
    const std::uint64_t bound = header ? declared_states : kMaxStates;
    if (s >= bound) in_.fail(state_index_problem(std::to_string(s), bound));
    if (t >= bound) in_.fail(state_index_problem(std::to_string(t), bound));
    if (const std::string problem = probability_problem(p); !problem.empty()) in_.fail(problem);
    if (s < state_) in_.fail(fmt::format("state {} follows state {}: the lines must be ordered by state", s, state_));
    if (s > state_) close_state(s);
    if (!open_ && choices_ == 0) {
      if (c != 0) in_.fail(fmt::format("state {} starts with choice {}: choice 0 is missing", s, c));
      open_ = true, choice_ = 0, choices_ = 1;
    } else if (c != choice_) {
      if (c < choice_) in_.fail(fmt::format("choice {} of state {} follows choice {}: the lines must be ordered by choice", c, s, choice_));
      if (c > choice_ + 1) in_.fail(fmt::format("choice {} of state {} follows choice {}: choice {} is missing", c, s, choice_, choice_ + 1));
      close_row();
      open_ = true, choice_ = c, choices_ = c + 1;
    }
    if (in_.tok.size() == fields + 1) names_.see(s, c, in_.tok[fields]);
    else names_.unnamed();
    max_target_ = std::max(max_target_, t);
    rows_.add(static_cast<std::uint32_t>(t), p, in_.line());
  }
  const std::uint64_t states = header ? declared_states : std::max(state_, max_target_) + 1;
  close_state(states);
  if (header && (rows_.rows != declared_choices || rows_.nnz != declared_nnz))
    in_.fail_at(1, fmt::format("the header declares {} choices and {} transitions but the file lists {} and {} "
                               "(last line {})", declared_choices, declared_nnz, rows_.rows, rows_.nnz, last_line));
  m.factors = {Factor{"action", names_.values(rows_.finish(m)), 1}};
  m.states = index_names(states);
}

// PRISM: `states nonzeros` then `state value`; Storm: `state value`.
void read_state_rewards(const fs::path& path, bool storm, Model& m) {
  Lines in(path);
  const std::uint64_t S = m.num_states(), A = m.num_actions();
  std::uint64_t declared = 0, seen = 0;
  std::vector<std::uint64_t> first(S, 0);
  if (!storm) {
    if (!in.next()) in.fail("the file is empty (expected a header `states nonzeros`)");
    in.columns(2, 2, "states nonzeros");
    if (in.index(in.tok[0], "the number of states") != S)
      in.fail(fmt::format("the header declares {} states but the model has {}", in.tok[0], S));
    declared = in.index(in.tok[1], "the number of rewards");
  }
  while (in.next()) {
    in.columns(2, 2, "state value");
    const std::uint64_t s = in.index(in.tok[0], "the state");
    if (s >= S) in.fail(state_index_problem(std::to_string(s), S));
    const double v = in.number(in.tok[1], "the reward");
    check_reward(in, v);
    if (first[s]) in.fail(fmt::format("state {} has a second reward (first at line {})", s, first[s]));
    first[s] = in.line();
    for (std::uint64_t a = 0; a < A; ++a)
      if (m.is_available(s * A + a)) m.reward[s * A + a] += v;  // an unavailable pair keeps reward 0
    ++seen;
  }
  if (!storm && seen != declared)
    in.fail_at(1, fmt::format("the header declares {} rewards but the file lists {}", declared, seen));
}

// PRISM: `states choices nonzeros` (chains: `states nonzeros`) then `state choice target value`
// (chains: `state target value`); Storm: the lines alone. Adds the expected reward to R(s,a).
void read_transition_rewards(const fs::path& path, bool storm, bool mdp, Model& m) {
  Lines in(path);
  const TransitionMatrix& P = m.transitions;
  const std::uint64_t S = m.num_states(), A = m.num_actions();
  std::uint64_t declared = 0, seen = 0;
  std::vector<bool> done(P.nnz(), false);
  // Per choice: how many of its transitions carry a reward, the first of them, whether all are
  // equal. A choice whose every transition carries reward v earns exactly v (its probabilities
  // sum to 1), so a written model reads back bit for bit; otherwise sum_t P(s,a,t) * v(t).
  std::vector<std::uint32_t> listed(P.num_rows(), 0);
  std::vector<double> first(P.num_rows(), 0.0), sum(P.num_rows(), 0.0);
  std::vector<bool> equal(P.num_rows(), true);
  if (!storm) {
    if (!in.next()) in.fail("the file is empty (expected a header)");
    in.columns(mdp ? 3 : 2, mdp ? 3 : 2, mdp ? "states choices nonzeros" : "states nonzeros");
    if (in.index(in.tok[0], "the number of states") != S)
      in.fail(fmt::format("the header declares {} states but the model has {}", in.tok[0], S));
    declared = in.index(in.tok.back(), "the number of rewards");
  }
  const std::size_t fields = mdp ? 4 : 3;
  while (in.next()) {
    in.columns(fields, fields, mdp ? "state choice target value" : "state target value");
    const std::uint64_t s = in.index(in.tok[0], "the state");
    const std::uint64_t c = mdp ? in.index(in.tok[1], "the choice") : 0;
    const std::uint64_t t = in.index(in.tok[fields - 2], "the target state");
    const double v = in.number(in.tok[fields - 1], "the reward");
    if (s >= S) in.fail(state_index_problem(std::to_string(s), S));
    if (c >= A || !m.is_available(s * A + c)) {  // a state's choices are the first rows of its group
      std::uint64_t has = 0;
      while (has < A && m.is_available(s * A + has)) ++has;
      in.fail(fmt::format("state {} has no choice {} (it has {})", s, c, has));
    }
    check_reward(in, v);
    const std::uint64_t row = s * A + c;
    const auto begin = P.column().begin() + static_cast<std::ptrdiff_t>(P.row_start()[row]);
    const auto end = P.column().begin() + static_cast<std::ptrdiff_t>(P.row_start()[row + 1]);
    const auto it = std::lower_bound(begin, end, t);
    if (it == end || *it != t)
      in.fail(fmt::format("a reward for a transition that does not exist: state {} choice {} has no transition to "
                          "state {}", s, c, t));
    const auto k = static_cast<std::size_t>(it - P.column().begin());
    if (done[k]) in.fail(fmt::format("state {} choice {} -> state {} has a second reward", s, c, t));
    done[k] = true;
    sum[row] += P.value()[k] * v;
    if (listed[row]++ == 0) first[row] = v;
    else if (v != first[row]) equal[row] = false;
    ++seen;
  }
  for (std::uint64_t r = 0; r < P.num_rows(); ++r)
    if (listed[r]) m.reward[r] += listed[r] == P.row_length(r) && equal[r] ? first[r] : sum[r];
  if (!storm && seen != declared)
    in.fail_at(1, fmt::format("the header declares {} rewards but the file lists {}", declared, seen));
}

void add_label(Lines& in, std::string name, std::vector<Label>& labels) {
  if (const std::string p = label_name_problem(name); !p.empty()) in.fail(p);
  for (const Label& l : labels)
    if (l.name == name) in.fail(fmt::format("the label \"{}\" is declared twice", name));
  labels.push_back({std::move(name), {}});
}

// PRISM: `0="init" 1="deadlock" …` then `state: id id …`; Storm: `#DECLARATION`, names, `#END`,
// then `state name name …`.
void read_labels(const fs::path& path, Model& m) {
  Lines in(path);
  const std::uint64_t S = m.num_states();
  if (!in.next(true)) in.fail("the file is empty (expected the label declarations)");
  std::vector<Label> labels;
  const bool storm = in.tok[0] == "#DECLARATION";
  if (storm) {
    for (;;) {
      if (!in.next(true)) in.fail("#DECLARATION has no #END");
      if (in.tok[0] == "#END") break;
      for (std::string_view t : in.tok) add_label(in, std::string(t), labels);
    }
  } else {
    for (std::string_view t : in.tok) {
      const std::size_t eq = t.find('=');
      if (eq == std::string_view::npos || t.size() < eq + 3 || t[eq + 1] != '"' || t.back() != '"')
        in.fail(fmt::format("expected declarations `id=\"name\"`, found \"{}\"", t));
      if (in.index(t.substr(0, eq), "a label id") != labels.size())
        in.fail(fmt::format("label ids must count up from 0; \"{}\" is not id {}", t, labels.size()));
      add_label(in, std::string(t.substr(eq + 2, t.size() - eq - 3)), labels);
    }
  }
  while (in.next()) {
    std::string_view first = in.tok[0];
    if (!storm) {
      if (!first.ends_with(':')) in.fail(fmt::format("expected `state: id id …`, found \"{}\"", first));
      first.remove_suffix(1);
    }
    const std::uint64_t s = in.index(first, "the state");
    if (s >= S) in.fail(state_index_problem(std::to_string(s), S));
    for (std::size_t k = 1; k < in.tok.size(); ++k) {
      std::size_t id = labels.size();
      if (storm) {
        for (std::size_t j = 0; j < labels.size(); ++j)
          if (labels[j].name == in.tok[k]) id = j;
        if (id == labels.size()) in.fail(fmt::format("the label \"{}\" was never declared", in.tok[k]));
      } else {
        id = in.index(in.tok[k], "a label id");
        if (id >= labels.size())
          in.fail(fmt::format("the label id {} was never declared (line 1 declares {})", id, labels.size()));
      }
      labels[id].states.push_back(static_cast<std::uint32_t>(s));
    }
  }
  for (Label& l : labels) {
    std::sort(l.states.begin(), l.states.end());
    l.states.erase(std::unique(l.states.begin(), l.states.end()), l.states.end());
  }
  // By name, as fa-mdp/1's labels object keeps them, so that a converted model reads back the same.
  std::sort(labels.begin(), labels.end(), [](const Label& a, const Label& b) { return a.name < b.name; });
  m.labels = std::move(labels);
}

// `(x,y)` then `index:(values)`: the text after the colon names the state.
void read_state_names(const fs::path& path, Model& m) {
  Lines in(path);
  const std::uint64_t S = m.num_states();
  if (!in.next()) in.fail("the file is empty (expected the variables' line)");
  std::vector<bool> named(S, false);
  std::unordered_map<std::string, std::uint64_t> seen;
  while (in.next()) {
    std::string joined;
    for (std::string_view t : in.tok) joined += t;
    const std::size_t colon = joined.find(':');
    if (colon == std::string::npos) in.fail("expected `state:(values)`");
    const std::uint64_t s = in.index(std::string_view(joined).substr(0, colon), "the state");
    if (s >= S) in.fail(state_index_problem(std::to_string(s), S));
    std::string name = joined.substr(colon + 1);
    if (name.empty()) in.fail(fmt::format("state {} has an empty name", s));
    if (named[s]) in.fail(fmt::format("state {} is named twice", s));
    if (const auto [it, fresh] = seen.emplace(name, s); !fresh)
      in.fail(fmt::format("the name {} names states {} and {}", name, it->second, s));
    named[s] = true;
    m.states[s] = std::move(name);
  }
  for (std::uint64_t s = 0; s < S; ++s)
    if (!named[s]) in.fail(fmt::format("state {} has no name (the file names {} of {} states)", s, seen.size(), S));
}

}  // namespace

bool is_explicit_transitions(const fs::path& path) {
  const fs::path inner = is_gzip(path) ? path.stem() : path;
  return inner.extension() == ".tra" || inner.extension() == ".drn";
}

bool explicit_gzip_supported() {
#ifdef APSOLVE_HAVE_ZLIB
  return true;
#else
  return false;
#endif
}

Model load_explicit_model(const ExplicitFiles& files, const LoadOptions& options) {
  Model m;
  std::string dialect;
  const std::uint64_t limit = memory_limit_or_default(options.memory_limit);
  if (explicit_detail::looks_like_drn(files.transitions)) {
    for (const fs::path* f : {&files.labels, &files.state_rewards, &files.transition_rewards, &files.states})
      if (!f->empty())
        throw InputError(f->string(), "", "a DRN file carries its own labels and rewards; give no companion files");
    m = explicit_detail::load_drn(files.transitions, files.reward_model, limit);
    dialect = "DRN";
  } else {
    if (!files.reward_model.empty())
      throw InputError(files.transitions.string(), "", "a reward model is chosen in a DRN file only; give the rewards' files");
    TraReader tra(files.transitions, limit);
    tra.read(m);
    dialect = fmt::format("{} explicit {}", tra.storm ? "Storm" : "PRISM", tra.mdp ? "MDP" : "Markov chain");
    m.reward.assign(m.transitions.num_rows(), 0.0);
    m.rebuild_schedule();
    if (!files.state_rewards.empty()) read_state_rewards(files.state_rewards, tra.storm, m);
    if (!files.transition_rewards.empty()) read_transition_rewards(files.transition_rewards, tra.storm, tra.mdp, m);
    if (!files.labels.empty()) read_labels(files.labels, m);
    if (!files.states.empty()) read_state_names(files.states, m);
  }
  fs::path stem = is_gzip(files.transitions) ? files.transitions.stem() : files.transitions;
  m.name = stem.stem().string();
  m.description = fmt::format("{} {}", dialect, files.transitions.filename().string());
  m.discount = 1.0;
  m.has_discount = false;
  m.rebuild_schedule();
  for (std::uint64_t r = 0; r < m.reward.size(); ++r)  // finite parts may sum past the largest double
    if (!std::isfinite(m.reward[r]))
      throw InputError(files.transitions.string(), "",
                       fmt::format("the reward of state {} choice {} sums to {}", r / m.num_actions(),
                                   r % m.num_actions(), m.reward[r]));
  m.initial.assign(m.num_states(), 0.0);
  const auto init = std::find_if(m.labels.begin(), m.labels.end(), [](const Label& l) { return l.name == "init"; });
  if (init != m.labels.end() && !init->states.empty()) {
    for (std::uint32_t s : init->states) m.initial[s] = 1.0 / static_cast<double>(init->states.size());
  } else {  // no "init" states: state 0, as PRISM takes it; a declared empty label then names it
    m.initial[0] = 1.0;
    if (init != m.labels.end()) init->states = {0};
  }
  return m;
}

void set_persistence(Model& model, std::span<const std::uint32_t> persistence) {
  if (persistence.size() != model.factors.size())
    throw std::invalid_argument(fmt::format("--persistence gives {} value(s) but the model has {} action factor(s)",
                                            persistence.size(), model.factors.size()));
  for (std::size_t k = 0; k < persistence.size(); ++k) {
    if (persistence[k] == 0) throw std::invalid_argument("--persistence values must be positive integers");
    model.factors[k].persistence = persistence[k];
  }
  model.rebuild_schedule();
}

}  // namespace apsolve
