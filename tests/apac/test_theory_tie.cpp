// The check that ties AP-AC to AP-PI (Section 3 vs Section 4): trained on the tabular
// FA-MDP environment, AP-AC's greedy policy reaches AP-PI's optimal objective, while SAC in
// AP-Env -- a stationary Markov policy -- stays at or below the best stationary value. Both
// objectives of the learned policies are exact (exact_greedy_objective), not Monte Carlo.
#include "apac_testing.hpp"

#include <fmt/format.h>

#include "apsolve/apac/tabular_env.hpp"
#include "apsolve/apac/train.hpp"
#include "apsolve/baselines.hpp"
#include "apsolve/format.hpp"
#include "apsolve/solvers.hpp"

using namespace apsolve;
using namespace apsolve::apac;

namespace {

struct Outcome {
  double mean = 0.0, worst = 1e300, best = -1e300;
  std::vector<std::shared_ptr<Agent>> agents;
};

Outcome learn(const Model& model, Algorithm algorithm, std::uint64_t steps, int seeds) {
  Outcome o;
  for (int seed = 1; seed <= seeds; ++seed) {
    TrainOptions options;
    options.algorithm = algorithm;
    options.steps = steps;
    options.eval_every = steps;
    options.eval_episodes = 1;
    options.start_steps = 1000;  // the measured table's setting: 10,000 would leave 4000 steps random
    options.update_after = 1000;
    options.seed = static_cast<std::uint64_t>(seed);
    // The paper's relaxed variant: with the one-hot variant's exact entropy at alpha = 0.01,
    // AP-AC's best seed on figure1-slippery reached 13.67, short of 13.99 (docs/apac.md).
    options.agent.discrete_policy = DiscretePolicy::relaxed;
    auto result = train([&] { return std::make_unique<TabularEnv>(model); }, options);
    TabularEnv env(model);
    const double v = exact_greedy_objective(*result.agent, env);
    MESSAGE(fmt::format("{} {} seed {}: exact objective {:.6f}", model.name, to_string(algorithm), seed, v));
    o.mean += v / seeds;
    o.worst = std::min(o.worst, v);
    o.best = std::max(o.best, v);
    o.agents.push_back(result.agent);
  }
  return o;
}

// The exact objective agrees with Monte Carlo on the c-persistent environment. A discounted
// return lies in [0, 1/(1-gamma)] = [0, 20], so the standard error over 4000 episodes is at most
// 10/sqrt(4000) = 0.16; allow 3 of them plus the horizon's tail 1e-3.
void check_monte_carlo(const Model& model, Agent& agent) {
  PersistentEnv env(std::make_unique<TabularEnv>(model), 21);
  env.seed(21);
  const auto mc = evaluate(agent, env, 4000, model.discount);
  const double exact = exact_greedy_objective(agent, TabularEnv(model));
  MESSAGE(fmt::format("{} {}: Monte Carlo {:.4f}, exact {:.4f}", model.name,
                      to_string(agent.layout().algorithm), mc.discounted_mean, exact));
  CHECK(std::abs(mc.discounted_mean - exact) <= 3 * 0.16 + 1e-3);
}

// every_seed: AP-AC's mean over 3 seeds within 1 % of the optimum; otherwise its best seed
// within 1 % and its mean above the best stationary value (the stochastic model at 4000 steps
// reaches the optimum for one seed in three; docs/apac.md).
void check_model(const std::string& file, std::uint64_t steps, bool monte_carlo, bool every_seed) {
  const Model model = load_model(std::string(APSOLVE_SOURCE_DIR) + "/models/" + file);
  const double optimum = solve_ap_pi(model).objective;
  const double stationary = solve_stationary(model).objective;
  REQUIRE(stationary < optimum - 0.5);  // the model separates the two classes
  const auto ap = learn(model, Algorithm::ap_ac, steps, 3);
  const auto sac = learn(model, Algorithm::sac_ap_env, steps, 3);
  MESSAGE(fmt::format("{}: AP-PI {:.6f}, best stationary {:.6f}, AP-AC mean {:.6f} (worst {:.6f}), "
                      "SAC in AP-Env mean {:.6f}", model.name, optimum, stationary, ap.mean, ap.worst,
                      sac.mean));
  // Tolerance: 1 % of the optimum (docs/apac.md).
  if (every_seed) {
    CHECK(ap.mean >= optimum - 0.01 * optimum);
  } else {
    CHECK(ap.best >= optimum - 0.01 * optimum);
    CHECK(ap.mean > stationary);
  }
  CHECK(ap.mean <= optimum + 1e-8);  // no policy beats the optimum (Theorem 3)
  // A stationary policy can never beat the best stationary one (up to the evaluation tolerance).
  CHECK(sac.mean <= stationary + 1e-8);
  if (monte_carlo) {
    check_monte_carlo(model, *ap.agents.front());
    check_monte_carlo(model, *sac.agents.front());
  }
}

}  // namespace

TEST_SUITE("theory_tie") {
  TEST_CASE("Figure 1: AP-AC reaches AP-PI's optimum, SAC in AP-Env stays at the stationary 0") {
    check_model("figure1.json", 4000, false, true);
  }
  TEST_CASE("figure1-slippery (stochastic): AP-AC reaches AP-PI, SAC in AP-Env <= stationary") {
    check_model("figure1-slippery.json", 4000, true, false);
  }
}
