// Writing PRISM's explicit files, Storm's dialect and DRN (apsolve/explicit.hpp). Every number
// is written in its shortest form that reads back to the same double ({} of fmt), so a model
// read back has the same probabilities and rewards bit for bit; the files go through OutputFile
// (temporaries, committed together once all are written).
#include <algorithm>
#include <iterator>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "apsolve/errors.hpp"
#include "apsolve/explicit.hpp"
#include "apsolve/output_file.hpp"

namespace apsolve {
namespace {

namespace fs = std::filesystem;

// One output file, written through a 1 MiB buffer.
class Out {
public:
  Out(const fs::path& path, const OutputOptions& options) : file_(path, options) { buf_.reserve(kChunk + 4096); }
  template <typename... T>
  void print(fmt::format_string<T...> f, T&&... args) {
    fmt::format_to(std::back_inserter(buf_), f, std::forward<T>(args)...);
    if (buf_.size() >= kChunk) flush();
  }
  void flush() {
    file_.write(buf_);
    buf_.clear();
  }
  void commit() {
    flush();
    file_.commit();
  }

private:
  static constexpr std::size_t kChunk = 1 << 20;
  OutputFile file_;
  std::string buf_;
};

bool has_blank(std::string_view t) {
  return t.empty() || t.find_first_of(" \t\r\n\"") != std::string_view::npos;
}

// The labels as written: the model's, with "init" (the initial distribution's support) first.
std::vector<Label> written_labels(const Model& m, const std::string& where) {
  Label init{"init", {}};
  for (std::uint32_t s = 0; s < m.num_states(); ++s)
    if (m.initial[s] > 0) init.states.push_back(s);
  const double p = 1.0 / static_cast<double>(init.states.size());
  for (std::uint32_t s : init.states)
    if (m.initial[s] != p)
      throw InputError(where, "", fmt::format("the initial distribution is not uniform over its {} state(s) (state {} "
                                              "has {}): the explicit formats give only the `init` states",
                                              init.states.size(), m.states[s], m.initial[s]));
  std::vector<Label> out{init};
  for (const Label& l : m.labels) {
    if (l.name != "init") out.push_back(l);
    else if (l.states != init.states)
      throw InputError(where, "", "the model's label \"init\" is not the support of its initial distribution");
  }
  return out;
}

}  // namespace

ExplicitDialect explicit_dialect_for(const fs::path& path, bool storm) {
  if (path.extension() == ".drn") return ExplicitDialect::drn;
  if (path.extension() == ".tra") return storm ? ExplicitDialect::storm : ExplicitDialect::prism;
  throw std::invalid_argument(fmt::format("{}: an explicit model's name ends in .tra or .drn", path.string()));
}

std::vector<fs::path> explicit_output_files(const Model& model, const fs::path& path, ExplicitDialect dialect,
                                            bool chain) {
  if (dialect == ExplicitDialect::drn) return {path};
  fs::path stem = path;
  stem.replace_extension();
  const auto with = [&](const char* ext) { return fs::path(stem.string() + ext); };
  const bool rewards = std::any_of(model.reward.begin(), model.reward.end(), [](double r) { return r != 0; });
  std::vector<fs::path> out{path, with(".lab")};
  if (dialect == ExplicitDialect::prism) {
    if (rewards) out.push_back(with(chain ? ".srew" : ".trew"));
    out.push_back(with(".sta"));
  } else if (rewards) {
    out.push_back(with(chain ? ".state.rew" : ".trans.rew"));
  }
  return out;
}

void write_explicit_model(const Model& m, const fs::path& path, ExplicitDialect dialect, bool chain,
                          const OutputOptions& options, std::string_view variables) {
  const std::string where = path.string();
  const std::uint32_t S = m.num_states(), A = m.num_actions();
  if (chain && A != 1) throw std::invalid_argument("a Markov chain has one action");
  for (double r : m.reward)
    if (r < 0)
      throw InputError(where, "", fmt::format("the model has a negative reward ({}): explicit reward structures are "
                                              "not negative", r));
  const std::vector<Label> labels = written_labels(m, where);
  // Action names where every joint action's label is one token, else the choice indices.
  std::vector<std::string> actions(A);
  bool named = true;
  for (std::uint32_t a = 0; a < A; ++a) {
    actions[a] = m.factors.size() == 1 ? m.factors[0].values[a] : m.action_label(a);
    named = named && !has_blank(actions[a]);
  }
  for (std::uint32_t a = 0; a < A && !named; ++a) actions[a] = std::to_string(a);
  const std::vector<fs::path> files = explicit_output_files(m, path, dialect, chain);
  const TransitionMatrix& P = m.transitions;
  const auto entries = [&](std::uint64_t row, auto&& f) {
    for (std::uint64_t k = P.row_start()[row]; k < P.row_start()[row + 1]; ++k) f(P.column()[k], P.value()[k]);
  };
  // A state's choices are its available rows, numbered 0 ... k-1 in the order of the joint
  // actions (docs/formats.md, "State-dependent choices"): a mask that keeps each state's first
  // actions, as the readers make it, reads back to the same model.
  std::uint64_t choices = 0;
  for (std::uint64_t row = 0; row < P.num_rows(); ++row) choices += m.is_available(row);
  const auto each_choice = [&](std::uint32_t s, auto&& f) {
    for (std::uint32_t a = 0, c = 0; a < A; ++a)
      if (m.is_available(m.row(s, a))) f(a, c++);
  };
  // Per state, the ids of the labels it carries.
  std::vector<std::vector<std::uint32_t>> carried(S);
  for (std::uint32_t id = 0; id < labels.size(); ++id)
    for (std::uint32_t s : labels[id].states) carried[s].push_back(id);

  std::vector<std::unique_ptr<Out>> outs;
  for (const fs::path& f : files) outs.push_back(std::make_unique<Out>(f, options));
  if (dialect == ExplicitDialect::drn) {
    Out& o = *outs[0];
    std::string name = m.name;
    std::replace_if(name.begin(), name.end(), [](char c) { return c == '\n' || c == '\r'; }, ' ');
    const bool rewards = std::any_of(m.reward.begin(), m.reward.end(), [](double r) { return r != 0; });
    o.print("// {} (written by apsolve)\n@type: {}\n@parameters\n\n@reward_models\n{}\n@nr_states\n{}\n@nr_choices\n{}\n"
            "@model\n", name, chain ? "DTMC" : "MDP", rewards ? "reward" : "", S, choices);
    for (std::uint32_t s = 0; s < S; ++s) {
      o.print("state {}", s);
      if (rewards && chain) o.print(" [{}]", m.reward[s]);
      for (std::uint32_t id : carried[s]) o.print(" {}", labels[id].name);
      o.print("\n");
      each_choice(s, [&](std::uint32_t a, std::uint32_t) {
        o.print("\taction {}", actions[a]);
        if (rewards && !chain) o.print(" [{}]", m.reward[m.row(s, a)]);
        o.print("\n");
        entries(m.row(s, a), [&](std::uint32_t t, double p) { o.print("\t\t{} : {}\n", t, p); });
      });
    }
  } else {
    const bool prism = dialect == ExplicitDialect::prism;
    Out& tra = *outs[0];
    if (prism) {
      if (chain) tra.print("{} {}\n", S, P.nnz());
      else tra.print("{} {} {}\n", S, choices, P.nnz());
    } else {
      tra.print("{}\n", chain ? "dtmc" : "mdp");
    }
    for (std::uint32_t s = 0; s < S; ++s)
      each_choice(s, [&](std::uint32_t a, std::uint32_t c) {
        entries(m.row(s, a), [&](std::uint32_t t, double p) {
          if (chain) tra.print("{} {} {}", s, t, p);
          else tra.print("{} {} {} {}", s, c, t, p);
          if (prism && named) tra.print(" {}\n", actions[a]);
          else tra.print("\n");
        });
      });
    Out& lab = *outs[1];
    if (prism) {
      for (std::uint32_t id = 0; id < labels.size(); ++id) lab.print("{}{}=\"{}\"", id ? " " : "", id, labels[id].name);
      lab.print("\n");
    } else {
      lab.print("#DECLARATION\n");
      for (std::uint32_t id = 0; id < labels.size(); ++id) lab.print("{}{}", id ? " " : "", labels[id].name);
      lab.print("\n#END\n");
    }
    for (std::uint32_t s = 0; s < S; ++s) {
      if (carried[s].empty()) continue;
      if (prism) lab.print("{}:", s);
      else lab.print("{}", s);
      for (std::uint32_t id : carried[s])
        if (prism) lab.print(" {}", id);
        else lab.print(" {}", labels[id].name);
      lab.print("\n");
    }
    std::size_t next = 2;
    if (files.size() > next && files[next].extension() != ".sta") {
      Out& rew = *outs[next++];
      // R(s,a) on every transition of (s,a): the reader takes a reward equal on a whole choice
      // as that reward itself, so the double comes back exactly.
      std::uint64_t n = 0;
      for (std::uint32_t s = 0; s < S; ++s)
        each_choice(s, [&](std::uint32_t a, std::uint32_t) {
          if (m.reward[m.row(s, a)] != 0) n += chain ? 1 : P.row_length(m.row(s, a));
        });
      if (prism) {
        if (chain) rew.print("{} {}\n", S, n);
        else rew.print("{} {} {}\n", S, choices, n);
      }
      for (std::uint32_t s = 0; s < S; ++s)
        each_choice(s, [&](std::uint32_t a, std::uint32_t c) {
          const double r = m.reward[m.row(s, a)];
          if (r == 0) return;
          if (chain) rew.print("{} {}\n", s, r);
          else entries(m.row(s, a), [&](std::uint32_t t, double) { rew.print("{} {} {} {}\n", s, c, t, r); });
        });
    }
    if (files.size() > next) {  // .sta: the names as they are where none has a blank, else the indices
      Out& sta = *outs[next];
      const bool names = std::none_of(m.states.begin(), m.states.end(), [](const std::string& n) { return has_blank(n); });
      sta.print("({})\n", variables);
      for (std::uint32_t s = 0; s < S; ++s)
        if (names) sta.print("{}:{}\n", s, m.states[s]);
        else sta.print("{}:({})\n", s, s);
    }
  }
  for (auto& o : outs) o->commit();
}

}  // namespace apsolve
