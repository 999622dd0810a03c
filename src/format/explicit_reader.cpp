// PRISM's and Storm's explicit files (apsolve/explicit.hpp), read line by line.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include <fmt/format.h>
#ifdef APSOLVE_HAVE_ZLIB
#include <zlib.h>
#endif

#include "apsolve/errors.hpp"
#include "apsolve/explicit.hpp"
#include "apsolve/limits.hpp"
#include "apsolve/model_checks.hpp"

namespace apsolve {
namespace {

namespace fs = std::filesystem;

bool is_gzip(const fs::path& path) { return path.extension() == ".gz"; }

// One file's lines, split at blanks; `#` lines are comments except where the caller keeps them.
// A name ending in .gz is read through zlib, as PRISM allows.
class Lines {
public:
  explicit Lines(const fs::path& path) : file_(path.string()) {
    if (is_gzip(path)) {
#ifdef APSOLVE_HAVE_ZLIB
      gz_ = gzopen(file_.c_str(), "rb");
      if (!gz_) throw InputError(file_, "", "cannot be opened");
      gzbuffer(gz_, 1 << 18);
      return;
#else
      throw InputError(file_, "", "this build reads no gzip-compressed files (configured without zlib)");
#endif
    }
    in_.open(path, std::ios::binary);
    if (!in_) throw InputError(file_, "", "cannot be opened");
  }
  ~Lines() {
#ifdef APSOLVE_HAVE_ZLIB
    if (gz_) gzclose(gz_);
#endif
  }
  Lines(const Lines&) = delete;
  Lines& operator=(const Lines&) = delete;
  bool next(bool keep_hash = false) {
    while (read_line()) {
      ++line_;
      if (!text_.empty() && text_.back() == '\r') text_.pop_back();
      tok.clear();
      std::size_t i = 0;
      while (i < text_.size()) {
        while (i < text_.size() && (text_[i] == ' ' || text_[i] == '\t')) ++i;
        const std::size_t j = i;
        while (i < text_.size() && text_[i] != ' ' && text_[i] != '\t') ++i;
        if (i > j) tok.emplace_back(text_.data() + j, i - j);
      }
      if (tok.empty() || (!keep_hash && tok[0].starts_with('#'))) continue;
      return true;
    }
    if (in_.bad()) fail("the file could not be read to its end");
    return false;
  }
  bool read_line() {
#ifdef APSOLVE_HAVE_ZLIB
    if (gz_) {
      text_.clear();
      char chunk[4096];
      for (;;) {
        if (!gzgets(gz_, chunk, sizeof chunk)) {
          int code = Z_OK;
          std::string_view message = gzerror(gz_, &code);  // zlib prefixes the file's name
          if (message.starts_with(file_ + ": ")) message.remove_prefix(file_.size() + 2);
          if (code != Z_OK) fail(fmt::format("the gzip stream is broken after this line: {}", message));
          return !text_.empty();
        }
        text_ += chunk;
        if (text_.back() == '\n') {
          text_.pop_back();
          return true;
        }
      }
    }
#endif
    return static_cast<bool>(std::getline(in_, text_));
  }
  [[noreturn]] void fail(const std::string& problem) const {
    throw InputError(file_, fmt::format("line {}", line_), problem);
  }
  [[noreturn]] void fail_at(std::uint64_t line, const std::string& problem) const {
    throw InputError(file_, fmt::format("line {}", line), problem);
  }
  std::uint64_t index(std::string_view t, std::string_view what) const {
    std::uint64_t v = 0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc{} || end != t.data() + t.size())
      fail(fmt::format("{} must be a non-negative integer, not \"{}\"", what, t));
    return v;
  }
  double number(std::string_view t, std::string_view what) const {
    double v = 0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec == std::errc::result_out_of_range) fail(fmt::format("{} \"{}\" is out of range", what, t));
    if (ec != std::errc{} || end != t.data() + t.size()) fail(fmt::format("{} must be a number, not \"{}\"", what, t));
    return v;
  }
  void columns(std::size_t min, std::size_t max, std::string_view form) const {
    if (tok.size() < min || tok.size() > max)
      fail(fmt::format("expected `{}`, found {} field(s)", form, tok.size()));
  }
  const std::string& file() const { return file_; }
  std::uint64_t line() const { return line_; }
  std::vector<std::string_view> tok;

private:
  std::string file_;
  std::ifstream in_;
#ifdef APSOLVE_HAVE_ZLIB
  gzFile gz_ = nullptr;
#endif
  std::string text_;
  std::uint64_t line_ = 0;
};

constexpr std::uint64_t kMaxStates = 0xFFFFFFFEull;  // 32-bit columns

struct Entry {
  std::uint32_t column;
  double value;
  std::uint64_t line;
};

// The transition file into the CSR, one choice's entries buffered at a time.
class TraReader {
public:
  TraReader(const fs::path& path, std::uint64_t memory_limit) : in_(path), limit_(memory_limit) {}
  void read(Model& m);
  bool storm = false, mdp = true;

private:
  void close_row();
  void close_state(std::uint64_t next);
  Lines in_;
  std::uint64_t limit_;  // the model's arrays, checked as they grow
  TransitionBuilder builder_;
  std::vector<Entry> row_;
  std::uint64_t state_ = 0, choice_ = 0, choices_ = 0, rows_ = 0, nnz_ = 0, max_target_ = 0;
  std::uint64_t first_choices_ = 0;  // of state 0
  bool open_ = false;                 // a row is being read
  std::vector<std::string> names_;   // state 0's action labels
  bool all_labelled_ = true, labels_agree_ = true;
};

void TraReader::close_row() {
  std::sort(row_.begin(), row_.end(), [](const Entry& a, const Entry& b) {
    return a.column != b.column ? a.column < b.column : a.line < b.line;
  });
  double sum = 0;
  std::uint64_t last = 0;
  for (std::size_t k = 0; k < row_.size(); ++k) {
    if (k && row_[k].column == row_[k - 1].column)
      in_.fail_at(row_[k].line, fmt::format("state {} choice {} lists the transition to state {} twice (also line {})",
                                            state_, choice_, row_[k].column, row_[k - 1].line));
    sum += row_[k].value;
    last = std::max(last, row_[k].line);
    builder_.add_entry(row_[k].column, row_[k].value);
  }
  if (const std::string p = probability_sum_problem(sum, fmt::format("the probabilities of state {} choice {}", state_, choice_));
      !p.empty())
    in_.fail_at(last, p);
  builder_.end_row();
  if ((nnz_ >> 20) != ((nnz_ + row_.size()) >> 20))  // every 2^20 entries: what the arrays hold so far
    check_memory(fmt::format("reading {} (line {})", in_.file(), in_.line()),
                 (nnz_ + row_.size()) * 12 + rows_ * 24 + state_ * 48, limit_);
  nnz_ += row_.size();
  ++rows_;
  row_.clear();
  open_ = false;
}

// Ends state_ (its choices_ rows read) and refuses states with another number of choices.
void TraReader::close_state(std::uint64_t next) {
  if (open_) close_row();
  if (choices_ == 0) in_.fail(fmt::format("state {} has no choices (no line starts with it)", state_));
  if (state_ == 0) first_choices_ = choices_;
  else if (choices_ != first_choices_)
    in_.fail(fmt::format("state {} has {} choice{} where state 0 has {}: state-dependent choices are not "
                         "supported yet", state_, choices_, choices_ == 1 ? "" : "s", first_choices_));
  builder_.end_state();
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
    builder_.reserve(std::min(declared_states, cap), std::min(declared_choices, cap), std::min(declared_nnz, cap));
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
    if (in_.tok.size() == fields + 1) {
      const std::string_view label = in_.tok[fields];
      if (s == 0) {
        if (names_.size() <= c) names_.resize(c + 1);
        names_[c] = label;
      } else if (c >= names_.size() || names_[c] != label) {
        labels_agree_ = false;
      }
    } else {
      all_labelled_ = false;
    }
    max_target_ = std::max(max_target_, t);
    row_.push_back({static_cast<std::uint32_t>(t), p, in_.line()});
  }
  const std::uint64_t states = header ? declared_states : std::max(state_, max_target_) + 1;
  close_state(states);
  if (header && (rows_ != declared_choices || nnz_ != declared_nnz))
    in_.fail_at(1, fmt::format("the header declares {} choices and {} transitions but the file lists {} and {} "
                               "(last line {})", declared_choices, declared_nnz, rows_, nnz_, last_line));
  m.transitions = builder_.finish_checked();
  std::vector<std::string> values = index_names(first_choices_);
  if (all_labelled_ && labels_agree_ && names_.size() == first_choices_) {
    std::vector<std::string> sorted = names_;
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end()) values = names_;
  }
  m.factors = {Factor{"action", std::move(values), 1}};
  m.states = index_names(states);
}

void check_reward(const Lines& in, double v) {
  if (const std::string p = finite_problem(v, "a reward"); !p.empty()) in.fail(p);
  if (v < 0) in.fail(fmt::format("the reward {} is negative (explicit reward structures are not negative)", v));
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
    for (std::uint64_t a = 0; a < A; ++a) m.reward[s * A + a] += v;
    ++seen;
  }
  if (!storm && seen != declared)
    in.fail_at(1, fmt::format("the header declares {} rewards but the file lists {}", declared, seen));
}

// PRISM: `states choices nonzeros` (chains: `states nonzeros`) then `state choice target value`
// (chains: `state target value`); Storm: the lines alone. Adds P(s,a,t) * value to R(s,a).
void read_transition_rewards(const fs::path& path, bool storm, bool mdp, Model& m) {
  Lines in(path);
  const TransitionMatrix& P = m.transitions;
  const std::uint64_t S = m.num_states(), A = m.num_actions();
  std::uint64_t declared = 0, seen = 0;
  std::vector<bool> done(P.nnz(), false);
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
    if (c >= A) in.fail(fmt::format("state {} has no choice {} (it has {})", s, c, A));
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
    m.reward[row] += P.value()[k] * v;
    ++seen;
  }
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
  return path.extension() == ".tra" || (is_gzip(path) && path.stem().extension() == ".tra");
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
  TraReader tra(files.transitions, memory_limit_or_default(options.memory_limit));
  tra.read(m);
  m.name = (is_gzip(files.transitions) ? files.transitions.stem().stem() : files.transitions.stem()).string();
  m.description = fmt::format("{} explicit {} {}", tra.storm ? "Storm" : "PRISM", tra.mdp ? "MDP" : "Markov chain",
                              files.transitions.filename().string());
  m.discount = 1.0;
  m.has_discount = false;
  m.rebuild_schedule();
  m.reward.assign(m.transitions.num_rows(), 0.0);
  if (!files.state_rewards.empty()) read_state_rewards(files.state_rewards, tra.storm, m);
  if (!files.transition_rewards.empty()) read_transition_rewards(files.transition_rewards, tra.storm, tra.mdp, m);
  if (!files.labels.empty()) read_labels(files.labels, m);
  if (!files.states.empty()) read_state_names(files.states, m);
  m.initial.assign(m.num_states(), 0.0);
  const auto init = std::find_if(m.labels.begin(), m.labels.end(), [](const Label& l) { return l.name == "init"; });
  if (init != m.labels.end() && !init->states.empty()) {
    for (std::uint32_t s : init->states) m.initial[s] = 1.0 / static_cast<double>(init->states.size());
  } else {
    m.initial[0] = 1.0;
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
