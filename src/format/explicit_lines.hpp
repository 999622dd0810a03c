// The line reader that PRISM's, Storm's and DRN's explicit readers share (src/format): one
// file's lines, plain or gzip-compressed, split at blanks, with the file:line of each problem.
#pragma once
#include <charconv>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>
#ifdef APSOLVE_HAVE_ZLIB
#include <zlib.h>
#endif

#include <algorithm>

#include "apsolve/errors.hpp"
#include "apsolve/limits.hpp"
#include "apsolve/model.hpp"
#include "apsolve/model_checks.hpp"

namespace apsolve::explicit_detail {

namespace fs = std::filesystem;

inline bool is_gzip(const fs::path& path) { return path.extension() == ".gz"; }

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
  // keep_blank: an empty line counts too (DRN's `@parameters` line).
  bool next(bool keep_hash = false, bool keep_blank = false) {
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
      if (tok.empty() ? !keep_blank : (!keep_hash && tok[0].starts_with('#'))) continue;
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
  const std::string& text() const { return text_; }  // the current line, without its end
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

inline constexpr std::uint64_t kMaxStates = 0xFFFFFFFEull;  // 32-bit columns

// The CSR as both readers build it: one choice's entries buffered, sorted by target, checked
// (no target twice, probabilities summing to 1) and appended; the memory limit is checked on
// the arrays every 2^20 entries, so an endless file is refused instead of exhausting memory.
class ChoiceRows {
public:
  explicit ChoiceRows(std::uint64_t memory_limit) : limit_(memory_limit) {}
  void add(std::uint32_t column, double value, std::uint64_t line) { row_.push_back({column, value, line}); }
  void close_row(const Lines& in, std::uint64_t state, std::uint64_t choice) {
    std::sort(row_.begin(), row_.end(), [](const Entry& a, const Entry& b) {
      return a.column != b.column ? a.column < b.column : a.line < b.line;
    });
    double sum = 0;
    std::uint64_t last = 0;
    for (std::size_t k = 0; k < row_.size(); ++k) {
      if (k && row_[k].column == row_[k - 1].column)
        in.fail_at(row_[k].line, fmt::format("state {} choice {} lists the transition to state {} twice (also line {})",
                                             state, choice, row_[k].column, row_[k - 1].line));
      sum += row_[k].value;
      last = std::max(last, row_[k].line);
      builder.add_entry(row_[k].column, row_[k].value);
    }
    if (const std::string p = probability_sum_problem(sum, fmt::format("the probabilities of state {} choice {}", state, choice));
        !p.empty())
      in.fail_at(row_.empty() ? in.line() : last, p);
    builder.end_row();
    if ((nnz >> 20) != ((nnz + row_.size()) >> 20))  // every 2^20 entries: what the arrays hold so far
      check_memory(fmt::format("reading {} (line {})", in.file(), in.line()),
                   (nnz + row_.size()) * 12 + rows * 24 + state * 48, limit_);
    nnz += row_.size();
    ++rows;
    row_.clear();
  }
  // Ends a state of `choices` rows: a state may have fewer choices than others.
  void end_state(const Lines& in, std::uint64_t state, std::uint64_t choices) {
    if (choices > kMaxActions) in.fail(fmt::format("state {} has {} choices, over the limit of {}", state, choices, kMaxActions));
    builder.end_state();
    choices_of_.push_back(static_cast<std::uint32_t>(choices));
  }
  // The CSR into m.transitions; returns A, the most choices of a state. A state with fewer has
  // the others not available (contract, "Explicit models"): empty rows after its own, marked in
  // m.available, with reward 0 in `reward` (one entry per read row, padded alike) when given.
  // The entries do not move; only the row offsets grow to |S| A + 1.
  std::uint32_t finish(Model& m, std::vector<double>* reward = nullptr) {
    TransitionMatrix::Arrays P = builder.finish_checked().release();
    const std::uint64_t S = choices_of_.size();
    const std::uint32_t A = S ? *std::max_element(choices_of_.begin(), choices_of_.end()) : 0;
    if (std::all_of(choices_of_.begin(), choices_of_.end(), [A](std::uint32_t c) { return c == A; })) {
      m.transitions = TransitionMatrix::from_checked_arrays(std::move(P));
      return A;
    }
    check_memory("the rows of a model with state-dependent choices", nnz * 12 + S * A * 25, limit_);
    std::vector<std::uint64_t> row_start(S * A + 1);
    std::vector<double> padded(reward ? S * A : 0, 0.0);
    m.available.assign(S * A, true);
    for (std::uint64_t s = 0, compact = 0; s < S; ++s)
      for (std::uint64_t a = 0; a < A; ++a) {
        row_start[s * A + a] = P.row_start[compact];
        if (a >= choices_of_[s]) {
          m.available[s * A + a] = false;
          continue;
        }
        if (reward) padded[s * A + a] = (*reward)[compact];
        ++compact;
      }
    row_start[S * A] = P.row_start.back();
    P.row_start = std::move(row_start);
    for (std::uint64_t s = 0; s <= S; ++s) P.group_start[s] = s * A;
    m.transitions = TransitionMatrix::from_checked_arrays(std::move(P));
    if (reward) *reward = std::move(padded);
    return A;
  }
  TransitionBuilder builder;
  std::uint64_t rows = 0, nnz = 0;

private:
  std::vector<std::uint32_t> choices_of_;  // per state
  struct Entry {
    std::uint32_t column;
    double value;
    std::uint64_t line;
  };
  std::uint64_t limit_;
  std::vector<Entry> row_;
};

// The action factor's values: the choices' action names where every choice has one and choice j
// carries the same name in every state (and the names are distinct), else the indices.
class ChoiceNames {
public:
  void see(std::uint64_t state, std::uint64_t choice, std::string_view name) {
    (void)state;  // a state with fewer choices names only its first ones
    if (names_.size() <= choice) names_.resize(choice + 1);
    if (names_[choice].empty()) names_[choice] = name;
    else if (names_[choice] != name) agree_ = false;
  }
  void unnamed() { all_named_ = false; }
  std::vector<std::string> values(std::uint64_t choices) const {
    if (all_named_ && agree_ && names_.size() == choices) {
      std::vector<std::string> sorted = names_;
      std::sort(sorted.begin(), sorted.end());
      if (std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end()) return names_;
    }
    return index_names(choices);
  }

private:
  std::vector<std::string> names_;  // choice j's name, from the first state that has it
  bool all_named_ = true, agree_ = true;
};

// Reads a reward: finite and not negative (explicit reward structures are not negative).
inline void check_reward(const Lines& in, double v) {
  if (const std::string p = finite_problem(v, "a reward"); !p.empty()) in.fail(p);
  if (v < 0) in.fail(fmt::format("the reward {} is negative (explicit reward structures are not negative)", v));
}

// Storm's DRN (src/format/drn_reader.cpp): the whole model from one file.
Model load_drn(const fs::path& path, const std::string& reward_model, std::uint64_t memory_limit);
// Whether the file's first line that is not blank starts a DRN file (`//` or `@`).
bool looks_like_drn(const fs::path& path);

}  // namespace apsolve::explicit_detail
