// The traffic family: a rows x cols grid of signalised junctions whose controllers switch at
// different rates (the paper's SUMO experiment, Fig. 4, c = (2,3,3,2) on a 2x2 grid).
// docs/generators.md has the full model.
//
// Queues: junction k = r*cols + c (row-major) has a north-south queue 2k and an east-west
// queue 2k+1, each holding 0..C cars; state index = mixed radix over queues, queue 0 first.
// Factor k: green direction of junction k, "ns" (0) or "ew" (1). One base step is short
// enough that at most one event happens (uniformisation), which keeps a row at <= 1+3J
// entries instead of 3^(2J):
//   arrival at queue i (prob. `arrival`, lost when the queue is full),
//   discharge of junction k's green queue (prob. `service`): the car joins the same
//     direction's queue at the next junction (south for ns, east for ew) or leaves the grid
//     at the edge; it waits when the queue is empty or the downstream queue is full,
//   nothing (the rest, > 0 because 2J*arrival + J*service < 1).
// Reward -sum of queue lengths (cars waiting per step).
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>

#include "common.hpp"

namespace apsolve {

namespace {

constexpr std::uint32_t kNone = UINT32_MAX;

std::vector<std::uint32_t> validate(const TrafficOptions& o) {
  using detail::require;
  require(o.rows >= 1 && o.cols >= 1, "traffic: --rows and --cols must be at least 1");
  require(std::uint64_t{o.rows} * o.cols <= 31,
          "traffic: at most 31 junctions (|A| = 2^junctions must stay under 2^31)");
  const std::uint32_t J = o.rows * o.cols;
  std::vector<std::uint32_t> c = detail::broadcast(o.persistence, J, "traffic: --persistence");
  require(o.capacity >= 1, "traffic: --capacity must be at least 1");
  require(o.arrival > 0.0 && o.service > 0.0, "traffic: --arrival and --service must be positive");
  require(2.0 * J * o.arrival + J * o.service < 1.0,
          fmt::format("traffic: 2*junctions*arrival + junctions*service must be below 1 (at "
                      "most one event per step), got {}",
                      2.0 * J * o.arrival + J * o.service));
  require(o.discount >= 0.0 && o.discount < 1.0, "traffic: --discount must be in [0, 1)");
  return c;
}

// Downstream queue of each queue, kNone at the edge of the grid.
std::vector<std::uint32_t> downstream(const TrafficOptions& o) {
  std::vector<std::uint32_t> out(2 * o.rows * o.cols, kNone);
  for (std::uint32_t r = 0; r < o.rows; ++r)
    for (std::uint32_t c = 0; c < o.cols; ++c) {
      const std::uint32_t k = r * o.cols + c;
      if (r + 1 < o.rows) out[2 * k] = 2 * (k + o.cols);
      if (c + 1 < o.cols) out[2 * k + 1] = 2 * (k + 1) + 1;
    }
  return out;
}

}  // namespace

ModelSize traffic_size(const TrafficOptions& o) {
  const std::vector<std::uint32_t> c = validate(o);
  const std::uint64_t J = o.rows * o.cols, Q = 2 * J, C = o.capacity, N = C + 1;
  const Schedule schedule(std::vector<std::uint32_t>(J, 2), c);
  ModelSize size;
  size.actions = schedule.num_actions();
  std::uint64_t states = 1;
  for (std::uint64_t i = 0; i < Q; ++i) states = mul_sat(states, N);
  size.states = states;
  size.pairs = mul_sat(states, size.actions);
  // Per (s,a): the stay entry, one arrival per non-full queue, one discharge per junction
  // whose green queue is non-empty and whose downstream queue (if any) is not full.
  // A queue is non-full in C of its N levels; half the actions make a given queue green.
  const std::uint64_t per_queue = mul_sat(C, states / N);  // states with q_i < C (or q_i > 0)
  const std::uint64_t exits = o.rows + o.cols;             // queues that leave the grid
  const std::uint64_t routed = mul_sat(mul_sat(C, C), states / N / N);
  std::uint64_t nnz = size.pairs;
  nnz = add_sat(nnz, mul_sat(size.actions, mul_sat(Q, per_queue)));
  nnz = add_sat(nnz, mul_sat(size.actions / 2,
                             add_sat(mul_sat(exits, per_queue), mul_sat(Q - exits, routed))));
  size.nnz = nnz;
  // Names "<ns>.<ew>/<ns>.<ew>/..." per junction.
  const std::uint64_t length = Q * detail::decimal_digits(C) + (Q - 1);
  size.name_bytes = mul_sat(states, detail::name_heap_bytes(length));
  return size;
}

void generate_traffic(const TrafficOptions& o, ModelSink& sink) {
  const ModelSize size = traffic_size(o);
  detail::check_counts("traffic model", size);
  const std::vector<std::uint32_t> persistence = validate(o);
  const std::uint32_t J = o.rows * o.cols, Q = 2 * J, C = o.capacity;
  const auto A = static_cast<std::uint32_t>(size.actions);
  const auto S = static_cast<std::uint32_t>(size.states);
  const std::vector<std::uint32_t> down = downstream(o);

  Model m;
  m.name = "traffic";
  m.description = fmt::format(
      "Traffic signals on a {}x{} grid (apgen traffic): state = queue of the north-south and "
      "east-west approach of each junction (0..{} cars, junctions row-major, names "
      "ns.ew/ns.ew/...); factor k = green direction of junction k, persistence {}. Per step "
      "at most one event: an arrival at a queue (prob {}), a discharge of a junction's green "
      "queue into the next junction's queue or out of the grid (prob {}), or nothing. "
      "Reward = -total queue length. See docs/generators.md.",
      o.rows, o.cols, C, fmt::join(persistence, ","), o.arrival, o.service);
  m.discount = o.discount;
  for (std::uint32_t r = 0; r < o.rows; ++r)
    for (std::uint32_t c = 0; c < o.cols; ++c)
      m.factors.push_back(detail::make_factor(fmt::format("j{}_{}", r, c), 2,
                                              persistence[r * o.cols + c], {"ns", "ew"}));
  m.rebuild_schedule();

  std::vector<std::uint32_t> stride(Q, 1);
  for (std::uint32_t i = Q - 1; i-- > 0;) stride[i] = stride[i + 1] * (C + 1);

  // The names first: the header lists them before any row.
  std::vector<std::uint32_t> queue(Q);
  auto decode = [&](std::uint32_t s) {
    std::uint32_t total = 0;
    for (std::uint32_t i = 0; i < Q; ++i) total += (queue[i] = s / stride[i] % (C + 1));
    return total;
  };
  m.states.reserve(S);
  std::string name;
  for (std::uint32_t s = 0; s < S; ++s) {
    decode(s);
    name.clear();
    for (std::uint32_t i = 0; i < Q; ++i) {
      if (i) name += i % 2 ? '.' : '/';
      name += std::to_string(queue[i]);
    }
    m.states.push_back(name);
  }
  m.initial.assign(S, 0.0);
  m.initial[0] = 1.0;  // every queue empty
  sink.begin(m, size);

  std::vector<std::pair<std::uint32_t, double>> row;
  std::vector<std::uint32_t> cols;
  std::vector<double> probs;
  for (std::uint32_t s = 0; s < S; ++s) {
    const std::uint32_t total = decode(s);
    for (std::uint32_t a = 0; a < A; ++a) {
      row.clear();
      double stay = 1.0;
      for (std::uint32_t i = 0; i < Q; ++i)
        if (queue[i] < C) row.emplace_back(s + stride[i], o.arrival), stay -= o.arrival;
      for (std::uint32_t k = 0; k < J; ++k) {
        const std::uint32_t g = 2 * k + m.schedule.digit(a, k);  // the green queue
        if (queue[g] == 0 || (down[g] != kNone && queue[down[g]] == C)) continue;
        const std::uint32_t to = s - stride[g] + (down[g] != kNone ? stride[down[g]] : 0);
        row.emplace_back(to, o.service), stay -= o.service;
      }
      row.emplace_back(s, stay);
      std::sort(row.begin(), row.end());
      cols.clear(), probs.clear();
      for (const auto& [c, p] : row) cols.push_back(c), probs.push_back(p);
      sink.add_row(cols, probs, -double(total));
    }
    sink.end_state();
  }
  sink.finish();
}

Model make_traffic(const TrafficOptions& o) {
  detail::check_size("traffic model", traffic_size(o), o.memory_limit);
  ModelBuilder b;
  generate_traffic(o, b);
  return b.take();
}

}  // namespace apsolve
