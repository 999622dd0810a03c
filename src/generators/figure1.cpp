// Figure 1 of the paper, reconstructed from the text of Section 3 (docs/figure1.md): a
// four-state chain where the optimal c-persistent policy must be non-stationary.
#include <array>

#include "common.hpp"

namespace apsolve {

namespace {

constexpr const char* kFigure1Description =
    "Figure 1 of 'Reinforcement Learning for Control with Multiple Frequencies', "
    "reconstructed: every c-persistent policy induced by a stationary deterministic policy "
    "is suboptimal. Factors x (persistence 2) and y (persistence 3), L = 6: x may change "
    "when t mod 2 = 0, y when t mod 3 = 0. Deterministic transitions: s0 -(1,1)-> s1, "
    "otherwise s0 stays; s1 -(1,1)-> s0, s1 -(0,1)-> s2, otherwise s1 stays; "
    "s2 -(0,1)-> s3, otherwise s2 stays; s3 is absorbing with reward 1 per step, every "
    "other reward is 0. Optimal non-stationary policy: at s0 play (1,0) at t = 0, 1, 2 "
    "(keeping x = 1 when x is free at t = 2), (1,1) at t = 3 when y is free -> s1 at t = 4, "
    "(0,1) at t = 4 when x is free -> s2 at t = 5, (0,1) persists at t = 5 -> s3 at t = 6; "
    "value gamma^6/(1-gamma) = 14.7018. Every stationary deterministic policy induces "
    "value 0: unless pi(s0) = (1,1) the agent never leaves s0; with pi(s0) = (1,1) it "
    "reaches s1 only at odd times, when x is not free, so it either bounces s0 <-> s1 "
    "forever (pi(s1) has y = 1, e.g. the naive policy pi(s0) = (1,1), pi(s1) = pi(s2) = "
    "(0,1) that is optimal without persistence) or sticks in s1 (pi(s1) has y = 0). "
    "Without persistence, c = (1,1), the optimum is gamma^3/(1-gamma) = 17.1475.";

}  // namespace

ModelSize figure1_size() { return ModelSize{4, 4, 16, 16, 0}; }

void generate_figure1(ModelSink& sink) {
  Model m;
  m.name = "figure1";
  m.description = kFigure1Description;
  m.discount = 0.95;
  m.states = {"s0", "s1", "s2", "s3"};
  m.factors = {detail::make_factor("x", 2, 2), detail::make_factor("y", 2, 3)};
  m.rebuild_schedule();
  m.initial = {1.0, 0.0, 0.0, 0.0};
  m.labels = {{"goal", {3}}};  // s3, for properties (docs/cli.md, "Properties")
  sink.begin(m, figure1_size());

  // next[s][a] with a = 2x + y (first factor most significant).
  constexpr std::uint32_t kStay = 4;
  constexpr std::array<std::array<std::uint32_t, 4>, 4> next{{
      {kStay, kStay, kStay, 1},  // s0: (1,1) -> s1
      {kStay, 2, kStay, 0},      // s1: (0,1) -> s2, (1,1) -> s0
      {kStay, 3, kStay, kStay},  // s2: (0,1) -> s3
      {kStay, kStay, kStay, kStay},
  }};
  const double one = 1.0;
  for (std::uint32_t s = 0; s < 4; ++s) {
    for (std::uint32_t a = 0; a < 4; ++a) {
      const std::uint32_t to = next[s][a] == kStay ? s : next[s][a];
      sink.add_row({&to, 1}, {&one, 1}, s == 3 ? 1.0 : 0.0);
    }
    sink.end_state();
  }
  sink.finish();
}

Model make_figure1() {
  ModelBuilder b;
  generate_figure1(b);
  return b.take();
}

}  // namespace apsolve
