// The property parser (PRISM/Storm syntax, the subset of the contract): recursive descent over
// the text, every error a PropertyError at the 1-based column where the text stops making sense.
#include <cctype>
#include <limits>

#include <fmt/format.h>

#include "apsolve/properties.hpp"

namespace apsolve {

PropertyError::PropertyError(std::size_t column, const std::string& problem)
    : InputError("property", fmt::format("column {}", column), problem), column_(column) {}

void require_discount(const Model& model, const std::string& file) {
  if (!model.has_discount)
    throw InputError(file, "/discount",
                     "the model has no discount (omitted or exactly 1): a discount is needed for "
                     "the discounted objective (0 <= discount < 1); ask for a property instead");
}

namespace {

class Parser {
public:
  explicit Parser(const std::string& text) : s_(text) {}

  Property property() {
    Property p;
    p.text = s_;
    skip();
    p.direction_column = col();
    if (eat_word("Pmax")) p.measure = Measure::probability, p.direction = Direction::max;
    else if (eat_word("Pmin")) p.measure = Measure::probability, p.direction = Direction::min;
    else if (eat_word("P")) p.measure = Measure::probability, p.direction = Direction::unique;
    else if (eat_word("Rmax")) p.measure = Measure::reward, p.direction = Direction::max;
    else if (eat_word("Rmin")) p.measure = Measure::reward, p.direction = Direction::min;
    else if (eat_word("R")) p.measure = Measure::reward, p.direction = Direction::unique;
    else fail("expected Pmax, Pmin, P, Rmax, Rmin or R");
    expect("=?", "expected \"=?\" (only queries are supported)");
    expect("[", "expected \"[\"");
    p.hold = constant(true, col());
    if (p.measure == Measure::probability) probability_path(p);
    else reward_path(p);
    expect("]", "expected \"]\"");
    skip();
    if (i_ != s_.size()) fail("unexpected text after the property");
    return p;
  }

private:
  void probability_path(Property& p) {
    skip();
    if (peek_word("F")) {
      eat_word("F");
      p.path = PathOperator::eventually;
      p.step_bound = bound(false);
      p.goal = formula();
      return;
    }
    p.hold = formula();
    skip();
    if (!eat_word("U")) fail("expected \"U\" (a path formula is F phi or phi U phi)");
    p.path = PathOperator::until;
    p.step_bound = bound(false);
    p.goal = formula();
  }

  void reward_path(Property& p) {
    skip();
    if (eat_word("F")) {
      p.path = PathOperator::eventually;
      skip();
      if (i_ < s_.size() && s_[i_] == '<') fail("step-bounded reachability rewards are not supported (use C<=k)");
      p.goal = formula();
    } else if (eat_word("C")) {
      p.path = PathOperator::cumulative;
      p.step_bound = bound(true);
    } else if (eat_word("LRA") || eat_word("S")) {
      p.path = PathOperator::long_run;
    } else {
      fail("expected F, C<=k, LRA or S in a reward property");
    }
  }

  // "<=k" after F, U or C; required for C.
  std::optional<std::uint64_t> bound(bool required) {
    skip();
    if (!eat("<=")) {
      if (required) fail("expected \"<=k\" (a step bound)");
      return std::nullopt;
    }
    skip();
    const std::size_t c = col();
    if (i_ >= s_.size() || !std::isdigit(static_cast<unsigned char>(s_[i_])))
      fail("a step bound must be a non-negative integer");
    std::uint64_t k = 0;
    while (i_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_]))) {
      const std::uint64_t d = static_cast<std::uint64_t>(s_[i_] - '0');
      if (k > (std::numeric_limits<std::uint32_t>::max() - d) / 10)
        throw PropertyError(c, "the step bound is too large (at most 4294967295)");
      k = k * 10 + d, ++i_;
    }
    if (i_ < s_.size() && (std::isalpha(static_cast<unsigned char>(s_[i_])) || s_[i_] == '.'))
      throw PropertyError(c, "a step bound must be a non-negative integer");
    return k;
  }

  StateFormula formula() {  // disjunction
    StateFormula left = conjunction();
    for (;;) {
      skip();
      const std::size_t c = col();
      if (!eat("|")) return left;
      left = binary(StateFormula::Kind::disjunction, std::move(left), conjunction(), c);
    }
  }
  StateFormula conjunction() {
    StateFormula left = unary();
    for (;;) {
      skip();
      const std::size_t c = col();
      if (!eat("&")) return left;
      left = binary(StateFormula::Kind::conjunction, std::move(left), unary(), c);
    }
  }
  StateFormula unary() {
    skip();
    const std::size_t c = col();
    if (eat("!")) {
      StateFormula f;
      f.kind = StateFormula::Kind::negation, f.column = c;
      f.operands.push_back(unary());
      return f;
    }
    if (eat("(")) {
      StateFormula f = formula();
      expect(")", "expected \")\"");
      return f;
    }
    if (eat("\"")) {
      const std::size_t end = s_.find('"', i_);
      if (end == std::string::npos) throw PropertyError(c, "unterminated label name");
      StateFormula f;
      f.kind = StateFormula::Kind::label, f.column = c, f.label = s_.substr(i_, end - i_);
      i_ = end + 1;
      return f;
    }
    if (eat_word("true")) return constant(true, c);
    if (eat_word("false")) return constant(false, c);
    fail("expected a state formula: a \"label\", true, false, ! or (");
  }

  static StateFormula constant(bool v, std::size_t c) {
    StateFormula f;
    f.kind = StateFormula::Kind::constant, f.value = v, f.column = c;
    return f;
  }
  static StateFormula binary(StateFormula::Kind kind, StateFormula a, StateFormula b, std::size_t c) {
    StateFormula f;
    f.kind = kind, f.column = c;
    f.operands.push_back(std::move(a));
    f.operands.push_back(std::move(b));
    return f;
  }

  void skip() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  std::size_t col() const { return i_ + 1; }
  bool eat(const char* token) {
    const std::string_view t(token);
    if (s_.compare(i_, t.size(), t) != 0) return false;
    i_ += t.size();
    return true;
  }
  bool peek_word(std::string_view w) const {
    if (s_.compare(i_, w.size(), w) != 0) return false;
    const std::size_t j = i_ + w.size();
    return j >= s_.size() || !(std::isalnum(static_cast<unsigned char>(s_[j])) || s_[j] == '_');
  }
  bool eat_word(std::string_view w) {
    skip();
    if (!peek_word(w)) return false;
    i_ += w.size();
    return true;
  }
  void expect(const char* token, const char* problem) {
    skip();
    if (!eat(token)) fail(problem);
  }
  [[noreturn]] void fail(const std::string& problem) const {
    const std::string got = i_ < s_.size() ? fmt::format(", got \"{}\"", s_.substr(i_, 12)) : ", got the end";
    throw PropertyError(col(), problem + got);
  }

  const std::string& s_;
  std::size_t i_ = 0;
};

bool absorbing(const Model& m, std::uint32_t s) {
  const TransitionMatrix& P = m.transitions;
  for (std::uint32_t a = 0; a < m.num_actions(); ++a) {
    const std::uint64_t r = m.row(s, a);
    for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j)
      if (P.value()[j] > 0 && P.column()[j] != s) return false;
  }
  return true;
}

}  // namespace

Property parse_property(const std::string& text) { return Parser(text).property(); }

std::vector<char> satisfying_states(const Model& model, const StateFormula& f) {
  const std::uint32_t S = model.num_states();
  std::vector<char> out(S, 0);
  switch (f.kind) {
    case StateFormula::Kind::constant:
      std::fill(out.begin(), out.end(), f.value ? 1 : 0);
      return out;
    case StateFormula::Kind::label: {
      for (const Label& l : model.labels)
        if (l.name == f.label) {
          for (std::uint32_t s : l.states) out[s] = 1;
          return out;
        }
      if (f.label == "init") {
        for (std::uint32_t s = 0; s < S; ++s) out[s] = model.initial[s] > 0;
        return out;
      }
      if (f.label == "deadlock") {
        for (std::uint32_t s = 0; s < S; ++s) out[s] = absorbing(model, s);
        return out;
      }
      std::string known;
      for (const Label& l : model.labels) known += (known.empty() ? "" : ", ") + ("\"" + l.name + "\"");
      throw PropertyError(f.column, fmt::format("the model defines no label \"{}\" (its labels: {})",
                                                f.label, known.empty() ? "none" : known));
    }
    case StateFormula::Kind::negation: {
      out = satisfying_states(model, f.operands[0]);
      for (char& c : out) c = !c;
      return out;
    }
    case StateFormula::Kind::conjunction:
    case StateFormula::Kind::disjunction: {
      out = satisfying_states(model, f.operands[0]);
      const std::vector<char> b = satisfying_states(model, f.operands[1]);
      const bool conj = f.kind == StateFormula::Kind::conjunction;
      for (std::uint32_t s = 0; s < S; ++s) out[s] = conj ? (out[s] && b[s]) : (out[s] || b[s]);
      return out;
    }
  }
  return out;
}

}  // namespace apsolve
