#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

#include <map>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apsolve/analysis.hpp"
#include "apsolve/limits.hpp"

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

// Per transition entry of a reached row: the edge map's node and label set (about 200 bytes
// with a short label), the graph's edge (about 100) and its DOT line (about 50); per reached
// node: the node set, the index map, the graph's node and its DOT line (about 150). Entries
// that share an edge share its map node; labels longer than 15 characters add their text.
std::uint64_t policy_graph_bytes(const Model& model, const PeriodicPolicy& policy, const Reachability& reach) {
  const Schedule& sc = model.schedule;
  const TransitionMatrix& P = model.transitions;
  std::uint64_t entries = 0, nodes = 0;
  for (std::uint32_t t = 0; t < sc.period(); ++t) {
    const std::uint32_t X = sc.fixed_count(t);
    for (std::uint64_t i = 0; i < reach.node_reached[t].size(); ++i) {
      if (!reach.node_reached[t][i]) continue;
      const std::uint64_t r = model.row(static_cast<std::uint32_t>(i / X), policy.actions[t][i]);
      entries += P.row_start()[r + 1] - P.row_start()[r];
      ++nodes;
    }
  }
  return add_sat(mul_sat(entries, 350), mul_sat(nodes, 150));
}

PolicyGraph policy_graph(const Model& model, const PeriodicPolicy& policy, const Reachability& reach,
                         std::uint64_t memory_limit) {
  check_memory("the policy's graph (--dot) beside the model", add_sat(model.bytes(), policy_graph_bytes(model, policy, reach)),
               memory_limit_or_default(memory_limit));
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
      for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j)
        if (P.value()[j] > 0)
          edges[{id(t, s), id(u, P.column()[j])}].insert(
              P.value()[j] == 1.0 ? model.action_label(a) : fmt::format("{} p={:.3g}", model.action_label(a), P.value()[j]));
    }
  }
  PolicyGraph g;
  std::map<std::uint64_t, std::size_t> index;
  for (std::uint64_t n : nodes) {
    index[n] = g.nodes.size();
    g.nodes.push_back({static_cast<std::uint32_t>(n / model.num_states()),
                       static_cast<std::uint32_t>(n % model.num_states())});
  }
  for (auto& [e, labels] : edges)  // a target was reached, so it is a node
    g.edges.push_back({index.at(e.first), index.at(e.second), {labels.begin(), labels.end()}});
  return g;
}

std::string policy_graph_dot(const Model& model, const PeriodicPolicy& policy,
                             const Reachability& reach, std::uint64_t memory_limit) {
  const PolicyGraph g = policy_graph(model, policy, reach, memory_limit);
  auto id = [&](std::size_t n) { return std::uint64_t{g.nodes[n].phase} * model.num_states() + g.nodes[n].state; };
  std::string out = fmt::format("digraph {} {{\n  rankdir=LR;\n  node [shape=circle];\n", quoted(model.name));
  for (std::size_t n = 0; n < g.nodes.size(); ++n)
    out += fmt::format("  n{} [label={}];\n", id(n),
                       quoted(fmt::format("{}\nt={}", model.states[g.nodes[n].state], g.nodes[n].phase)));
  for (const PolicyGraph::Edge& e : g.edges) {
    std::string label;
    for (const auto& l : e.labels) label += (label.empty() ? "" : "\n") + l;
    out += fmt::format("  n{} -> n{} [label={}];\n", id(e.from), id(e.to), quoted(label));
  }
  return out + "}\n";
}

namespace {

void set_nonblocking(int fd) { ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK); }

// Stops the child: SIGTERM, a second to go, then SIGKILL; always reaped.
void stop_child(pid_t pid) {
  ::kill(pid, SIGTERM);
  for (int i = 0; i < 100; ++i) {
    if (::waitpid(pid, nullptr, WNOHANG) == pid) return;
    ::usleep(10'000);
  }
  ::kill(pid, SIGKILL);
  while (::waitpid(pid, nullptr, 0) < 0 && errno == EINTR) {}
}

}  // namespace

RenderResult render_png(const std::string& dot_text, const RenderOptions& options) {
  using Outcome = RenderResult::Outcome;
  RenderResult res;
  // The DOT text goes in on stdin and the PNG comes back on stdout: no file names reach
  // Graphviz, and the caller writes the PNG like every other output.
  int in[2], out[2], err[2];
  if (::pipe2(in, O_CLOEXEC) != 0) return {Outcome::failed, {}, std::strerror(errno)};
  if (::pipe2(out, O_CLOEXEC) != 0) {
    ::close(in[0]), ::close(in[1]);
    return {Outcome::failed, {}, std::strerror(errno)};
  }
  if (::pipe2(err, O_CLOEXEC) != 0) {
    for (int fd : {in[0], in[1], out[0], out[1]}) ::close(fd);
    return {Outcome::failed, {}, std::strerror(errno)};
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, in[0], 0);
  posix_spawn_file_actions_adddup2(&actions, out[1], 1);
  posix_spawn_file_actions_adddup2(&actions, err[1], 2);
  std::vector<std::string> args{"dot", "-Tpng"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  // The tools ignore SIGPIPE; Graphviz gets the default back.
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t defaults;
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGPIPE);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGDEF);
  pid_t pid = -1;
  const int spawned = posix_spawnp(&pid, "dot", &actions, &attr, argv.data(), environ);
  posix_spawnattr_destroy(&attr);
  posix_spawn_file_actions_destroy(&actions);
  for (int fd : {in[0], out[1], err[1]}) ::close(fd);
  if (spawned != 0) {
    for (int fd : {in[1], out[0], err[0]}) ::close(fd);
    return {spawned == ENOENT ? Outcome::not_installed : Outcome::failed, {},
            spawned == ENOENT ? "Graphviz `dot` not found" : std::strerror(spawned)};
  }
  int to_child = in[1];
  for (int fd : {in[1], out[0], err[0]}) set_nonblocking(fd);
  std::size_t sent = 0;
  std::string diagnostics;
  bool out_open = true, err_open = true;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration<double>(options.timeout_seconds);
  res.outcome = Outcome::rendered;
  while (out_open || err_open) {
    if (options.stop && options.stop->load()) { res.outcome = Outcome::interrupted; break; }
    if (std::chrono::steady_clock::now() > deadline) { res.outcome = Outcome::timed_out; break; }
    if (res.png.size() > options.max_bytes) { res.outcome = Outcome::too_large; break; }
    pollfd fds[3] = {{out[0], POLLIN, 0}, {err[0], POLLIN, 0}, {to_child, POLLOUT, 0}};
    const int n = ::poll(fds, to_child >= 0 ? 3 : 2, 100);
    if (n < 0 && errno != EINTR) { res.outcome = Outcome::failed; break; }
    if (n <= 0) continue;
    char buf[65536];
    auto drain = [&](pollfd& p, std::string& into, bool& open, std::size_t cap) {
      if (!(p.revents & (POLLIN | POLLHUP | POLLERR))) return;
      const ssize_t r = ::read(p.fd, buf, sizeof buf);
      if (r > 0) into.append(buf, std::min<std::size_t>(static_cast<std::size_t>(r), cap - std::min(cap, into.size())));
      else if (r == 0 || (errno != EAGAIN && errno != EINTR)) open = false;
    };
    if (out_open) drain(fds[0], res.png, out_open, SIZE_MAX);
    if (err_open) drain(fds[1], diagnostics, err_open, 4096);
    if (to_child >= 0 && (fds[2].revents & (POLLOUT | POLLERR | POLLHUP))) {
      const ssize_t w = ::write(to_child, dot_text.data() + sent, dot_text.size() - sent);
      if (w > 0) sent += static_cast<std::size_t>(w);
      if ((w < 0 && errno != EAGAIN && errno != EINTR) || sent == dot_text.size()) {
        ::close(to_child);
        to_child = -1;
      }
    }
  }
  if (to_child >= 0) ::close(to_child);
  ::close(out[0]);
  ::close(err[0]);
  if (res.outcome != Outcome::rendered) {
    stop_child(pid);
    res.png.clear();
    res.message = res.outcome == Outcome::timed_out
                      ? fmt::format("Graphviz `dot` did not finish within {:g} s", options.timeout_seconds)
                  : res.outcome == Outcome::too_large ? "the PNG outgrew the size limit"
                  : res.outcome == Outcome::interrupted ? "interrupted"
                                                        : "waiting for Graphviz `dot` failed";
    return res;
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) { status = -1; break; }
    if (options.stop && options.stop->load()) {
      stop_child(pid);
      return {Outcome::interrupted, {}, "interrupted"};
    }
  }
  while (!diagnostics.empty() && (diagnostics.back() == '\n' || diagnostics.back() == '\r')) diagnostics.pop_back();
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || res.png.empty()) {
    res.outcome = Outcome::failed;
    res.png.clear();
    res.message = fmt::format("Graphviz `dot` {}{}{}",
                              WIFSIGNALED(status) ? fmt::format("was killed by signal {}", WTERMSIG(status))
                              : WIFEXITED(status) ? fmt::format("exited with status {}", WEXITSTATUS(status))
                                                  : std::string("failed"),
                              diagnostics.empty() ? "" : ": ", diagnostics);
  }
  return res;
}

}  // namespace apsolve
