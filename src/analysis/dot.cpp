#include <spawn.h>
#include <sys/wait.h>

#include <map>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apsolve/analysis.hpp"

extern char** environ;

namespace apsolve {

namespace {
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '\n') { out += "\\n"; continue; }  // DOT's line break inside a label
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}
}  // namespace

std::string policy_graph_dot(const Model& model, const PeriodicPolicy& policy,
                             const Reachability& reach) {
  const Schedule& sc = model.schedule;
  const std::uint32_t L = sc.period();
  const TransitionMatrix& P = model.transitions;
  // Edge (t, s) -> (t+1, s') with the set of (action, probability) labels that take it.
  std::map<std::pair<std::uint64_t, std::uint64_t>, std::set<std::string>> edges;
  std::set<std::uint64_t> nodes;
  auto id = [&](std::uint32_t t, std::uint32_t s) { return std::uint64_t{t} * model.num_states() + s; };
  for (std::uint32_t t = 0; t < L; ++t) {
    const std::uint32_t X = sc.fixed_count(t), u = (t + 1) % L;
    for (std::uint64_t i = 0; i < reach.node_reached[t].size(); ++i) {
      if (!reach.node_reached[t][i]) continue;
      const auto s = static_cast<std::uint32_t>(i / X);
      const std::uint32_t a = policy.actions[t][i];
      nodes.insert(id(t, s));
      const std::uint64_t r = model.row(s, a);
      for (std::uint64_t j = P.row_start[r]; j < P.row_start[r + 1]; ++j)
        if (P.value[j] > 0)
          edges[{id(t, s), id(u, P.column[j])}].insert(
              P.value[j] == 1.0 ? model.action_label(a) : fmt::format("{} p={:.3g}", model.action_label(a), P.value[j]));
    }
  }
  std::string out = fmt::format("digraph {} {{\n  rankdir=LR;\n  node [shape=circle];\n", quoted(model.name));
  for (std::uint64_t n : nodes)
    out += fmt::format("  n{} [label={}];\n", n,
                       quoted(fmt::format("{}\nt={}", model.states[n % model.num_states()], n / model.num_states())));
  for (const auto& [e, labels] : edges) {
    std::string label;
    for (const auto& l : labels) label += (label.empty() ? "" : "\n") + l;
    out += fmt::format("  n{} -> n{} [label={}];\n", e.first, e.second, quoted(label));
  }
  return out + "}\n";
}

namespace {
// A relative name that starts with '-' would be read as an option: "./-x" is the same file.
std::string not_an_option(const std::string& path) { return path.starts_with('-') ? "./" + path : path; }
}  // namespace

bool render_png(const std::string& dot_file, const std::string& png_file) {
  std::vector<std::string> args{"dot", "-Tpng", "-o" + not_an_option(png_file), not_an_option(dot_file)};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid;
  if (posix_spawnp(&pid, "dot", nullptr, nullptr, argv.data(), environ) != 0) return false;
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return false;
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

}  // namespace apsolve
