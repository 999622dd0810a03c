// apac-train: trains one (task, algorithm, seed, steps) run of AP-AC or a SAC baseline and
// writes a CSV of deterministic evaluations on the c-persistent task and the final actor
// beside it; --evaluate replays a saved actor (docs/apac.md).
#include <unistd.h>

#include <torch/torch.h>

#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <fmt/ranges.h>

#include "apsolve/apac/policy.hpp"
#include "apsolve/apac/tabular_env.hpp"
#include "apsolve/apac/tasks.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "cli/common.hpp"

using apsolve::InputError;
using apsolve::pointer_token;
using apsolve::write_file_atomic;
namespace cli = apsolve::cli;
using namespace apsolve::apac;

namespace {

// --config FILE: a JSON object whose keys are the long option names; they come before the
// command line's own options, so the command line wins.
std::vector<std::string> config_arguments(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "", "cannot be read");
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path, "", fmt::format("not JSON: {}", e.what()));
  }
  if (!doc.is_object()) throw InputError(path, "", "must be an object of option names");
  std::vector<std::string> args;
  for (const auto& [key, value] : doc.items()) {
    if (key == "config") throw InputError(path, "/config", "configs do not nest");
    std::string text;
    if (value.is_string()) text = value.get<std::string>();
    else if (value.is_number() || value.is_boolean()) text = value.dump();
    else if (value.is_array()) {
      for (const auto& v : value) text += (text.empty() ? "" : ",") + v.dump();
    } else {
      throw InputError(path, "/" + pointer_token(key), "must be a string, number, boolean or array");
    }
    args.push_back(fmt::format("--{}={}", key, text));
  }
  return args;
}

// "100,100" -> {100, 100}; every entry an integer in [1, 65536].
std::vector<std::int64_t> parse_list(const std::string& option, const std::string& text) {
  std::vector<std::int64_t> out;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    std::size_t used = 0;
    long long v = 0;
    try { v = std::stoll(item, &used); } catch (...) { used = 0; }
    if (used != item.size() || v <= 0 || v > 1 << 16)
      throw CLI::ValidationError(option, "a comma-separated list of integers in [1, 65536]");
    out.push_back(v);
  }
  if (out.empty()) throw CLI::ValidationError(option, "at least one entry");
  return out;
}

std::string csv_header() {
  return "step,episodes,return_mean,return_std,discounted_mean,train_return,alpha,critic_loss,"
         "actor_loss,seconds,exact_objective,log_prob,updates,switch_rates\n";
}

// alpha and the losses are means over the interval's gradient steps; switch_rates lists one
// rate per factor, separated by ';' (discrete tasks).
std::string csv_row(const EvaluationRecord& e) {
  std::string rates;
  for (double r : e.switch_rates) rates += fmt::format("{}{:.4f}", rates.empty() ? "" : ";", r);
  return fmt::format("{},{},{:.6f},{:.6f},{:.6f},{:.6f},{:.6g},{:.6g},{:.6g},{:.2f},{},{:.6g},{},{}\n",
                     e.step, e.episodes, e.return_mean, e.return_std, e.discounted_mean,
                     e.train_return, e.alpha, e.critic_loss, e.actor_loss, e.seconds,
                     e.exact_objective ? fmt::format("{:.8f}", *e.exact_objective) : "",
                     e.log_prob, e.updates, rates);
}

std::string algorithm_names() {
  std::vector<std::string> names;
  for (auto a : all_algorithms()) names.push_back(to_string(a));
  return fmt::format("{}", fmt::join(names, ", "));
}

// --evaluate: the saved actor's deterministic episodes on the task, one CSV row each, and with
// `trajectory` the first episode's steps.
int replay(const std::string& path, const EnvFactory& factory, std::uint32_t episodes,
           std::optional<std::uint64_t> seed, std::optional<double> gamma, const std::string& csv,
           const std::string& trajectory, bool quiet) {
  PersistentEnv env(factory(), 0);
  LoadedPolicy policy;
  try {
    policy = load_policy(path, env.action_space(), env.observation_size());
  } catch (const std::invalid_argument& e) {
    fmt::print(stderr, "apac-train: error: {}\n", e.what());
    return cli::kExitBadInput;
  }
  // By default the very episodes of the evaluation that scored the actor.
  env.seed(seed ? evaluation_seed(*seed, 0) : evaluation_seed(policy.info.seed, policy.info.evaluation));
  const std::uint32_t obs_size = env.observation_size(), width = env.action_space().width();
  std::string steps = "t,phase";
  for (std::uint32_t i = 0; i < obs_size; ++i) steps += fmt::format(",obs_{}", i);
  for (std::uint32_t i = 0; i < width; ++i) steps += fmt::format(",action_{}", i);
  steps += ",reward,terminal\n";
  const std::uint32_t period = env.action_space().period();
  StepObserver observer;
  if (!trajectory.empty())
    observer = [&](std::uint32_t ep, std::uint32_t t, std::span<const float> obs,
                   std::span<const float> applied, double reward, bool terminal) {
      if (ep != 0) return;
      steps += fmt::format("{},{},{:.9g},{:.9g},{:.9g},{}\n", t, t % period, fmt::join(obs, ","),
                           fmt::join(applied, ","), reward, terminal ? 1 : 0);
    };
  const auto e = evaluate(*policy.agent, env, episodes, gamma.value_or(env.discount()), observer);
  std::string table = "episode,return,discounted_return,steps\n";
  for (std::size_t i = 0; i < e.episode_returns.size(); ++i)
    table += fmt::format("{},{:.6f},{:.6f},{}\n", i, e.episode_returns[i], e.episode_discounted[i],
                         e.episode_steps[i]);
  if (!trajectory.empty()) write_file_atomic(trajectory, steps);
  if (csv.empty()) fmt::print("{}", table);
  else write_file_atomic(csv, table);
  if (!quiet)
    fmt::print(stderr, "{} ({}, step {}): {} episodes, return {:.2f} ± {:.2f} (discounted {:.4f})\n",
               path, policy.info.task, policy.info.step, episodes, e.return_mean, e.return_std,
               e.discounted_mean);
  return cli::kExitSolved;
}

}  // namespace

int main(int argc, char** argv) {
  return cli::guarded_main([&]() -> int {
    CLI::App app("apac-train: AP-AC and the SAC baselines on tasks with multiple control frequencies");
    app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
    TrainOptions o;
    std::string task, algorithm = "ap-ac", csv, hidden = "100,100", config;
    std::optional<double> alpha, gamma;
    unsigned threads = 1;
    bool quiet = false, force_progress = false;
    bool list_tasks = false;
    app.add_flag("--list-tasks", list_tasks, "print the built-in task names and exit");
    app.add_option("--task", task, fmt::format("{}, or an fa-mdp/1 model file (.json, .cbor, .msgpack)",
                                               fmt::join(builtin_task_names(), ", ")));
    app.add_option("--algorithm", algorithm, algorithm_names())->capture_default_str();
    app.add_option("--seed", o.seed, "seed of everything random (networks, noise, task)")->capture_default_str();
    app.add_option("--steps", o.steps, "environment steps")->capture_default_str()->check(CLI::PositiveNumber);
    app.add_option("--eval-every", o.eval_every, "steps between deterministic evaluations")->capture_default_str()->check(CLI::PositiveNumber);
    app.add_option("--eval-episodes", o.eval_episodes, "episodes per evaluation")->capture_default_str()->check(CLI::PositiveNumber);
    app.add_option("--start-steps", o.start_steps, "uniformly random actions before the policy acts")->capture_default_str();
    app.add_option("--update-after", o.update_after, "the first gradient step follows this step")->capture_default_str();
    app.add_option("--buffer-size", o.buffer_size, "replay buffer capacity")->capture_default_str()->check(CLI::PositiveNumber);
    app.add_option("--batch-size", o.batch_size, "samples per minibatch")->capture_default_str()->check(CLI::PositiveNumber);
    app.add_option("--gradient-steps", o.gradient_steps, "gradient steps per environment step")->capture_default_str();
    app.add_option("--lr", o.agent.learning_rate, "Adam learning rate")->capture_default_str()->check(CLI::PositiveNumber);
    app.add_option("--tau", o.agent.tau, "target smoothing coefficient")->capture_default_str()->check(CLI::Range(0.0, 1.0));
    app.add_option("--gamma", gamma, "discount (default: the task's, 0.99 for MuJoCo)")->check(CLI::Range(0.0, 1.0));
    app.add_option("--alpha", alpha, "fixed entropy coefficient (default: tuned to -dim(A) for continuous tasks, 0.01 for discrete)")->check(CLI::NonNegativeNumber);
    app.add_option("--initial-log-alpha", o.agent.initial_log_alpha, "log of the tuned entropy coefficient at the start")->capture_default_str();
    app.add_option("--temperature", o.agent.temperature, "relaxed categorical temperature")->capture_default_str()->check(CLI::PositiveNumber);
    std::string discrete_policy = "one-hot", entropy_scope = "all", std_param = "exp-clamp",
                critic = "twin-q", time_limit = "bootstrap";
    app.add_option("--std", std_param, "the Gaussian's standard deviation: exp-clamp (exp of log sigma clamped to [-20, 2]) or softplus")->capture_default_str();
    app.add_option("--critic", critic, "twin-q (SAC v2) or sac-v1 (twin Q and a state-value network; not ap-ac)")->capture_default_str();
    app.add_option("--time-limit", time_limit, "an episode's end by the time limit: bootstrap (not terminal) or terminal")->capture_default_str();
    app.add_option("--discrete-policy", discrete_policy, "one-hot (one-hot actions, categorical entropy, Q of the relaxed sample in the actor loss), straight-through (the same with a straight-through gradient) or relaxed (Concrete samples and density)")->capture_default_str();
    app.add_option("--entropy-scope", entropy_scope, "AP-AC's entropy term and alpha target: all factors (the paper) or the free ones at t")->capture_default_str();
    TaskSettings task_settings;
    app.add_option("--decision-seconds", task_settings.decision_seconds, "sumo-2x2: simulated seconds per decision (default 3)")->check(CLI::Range(1, 3600));
    app.add_option("--yellow-seconds", task_settings.yellow_seconds, "sumo-2x2: yellow seconds before a red (default 2)")->check(CLI::Range(0, 3600));
    app.add_option("--sumo-scenario", task_settings.sumo_scenario, "sumo-2x2: paper (the paper's text, default) or sumo-rl (the authors' code: SUMO-RL's 2x2grid network, flows and minimum greens)");
    app.add_option("--checkpoint", o.checkpoint, "checkpoint file: written every --checkpoint-every steps, resumed from when it exists");
    app.add_option("--checkpoint-every", o.checkpoint_every, "steps between checkpoints (0: after each evaluation)")->capture_default_str();
    bool no_buffer = false;
    app.add_flag("--checkpoint-without-buffer", no_buffer, "leave the replay buffer out of checkpoints (a resumed run refills it)");
    std::string policy_file, evaluate_policy, trajectory;
    app.add_option("--policy", policy_file, "the final actor's file (default: the CSV's name with .policy)");
    app.add_flag("--policy-each-evaluation", o.policy_each_evaluation, "also write each evaluation's actor, as NAME-stepN.policy");
    app.add_option("--evaluate", evaluate_policy, "replay a saved actor on --task instead of training");
    std::uint32_t episodes = 30;
    app.add_option("--episodes", episodes, "--evaluate: episodes")->capture_default_str()->check(CLI::PositiveNumber);
    app.add_option("--trajectory", trajectory, "--evaluate: the first episode's observations, applied actions and rewards as CSV");
    app.add_option("--hidden", hidden, "hidden layer widths")->capture_default_str();
    app.add_option("--threads", threads, "libtorch intra-op threads")->capture_default_str()->check(CLI::PositiveNumber);
    std::string persistence;
    app.add_option("--persistence", persistence, "replace the task's persistence vector: c_1,...,c_m, one per action factor (App. F.2)");
    app.add_option("--csv", csv, "evaluation CSV (rewritten atomically after each evaluation)");
    app.add_option("--config", config, "JSON object of option names to values; the command line wins");
    app.add_flag("--quiet", quiet, "no progress line and no evaluation lines");
    app.add_flag("--progress", force_progress, "progress line on stderr even when it is not a terminal");

    std::vector<std::string> args;
    for (int i = 1; i < argc; ++i) {
      std::string a = argv[i];
      if (a == "--config" && i + 1 < argc) config = argv[i + 1];
      else if (a.starts_with("--config=")) config = a.substr(9);
    }
    if (!config.empty()) args = config_arguments(config);
    for (int i = 1; i < argc; ++i) args.emplace_back(argv[i]);
    std::vector<char*> av{argv[0]};
    for (auto& a : args) av.push_back(a.data());
    CLI11_PARSE_OR_USAGE(app, static_cast<int>(av.size()), av.data());

    if (list_tasks) {
      for (const auto& name : builtin_task_names()) fmt::print("{}\n", name);
      return cli::kExitSolved;
    }
    if (task.empty()) {
      fmt::print(stderr, "apac-train: error: --task is required\nRun 'apac-train --help' for usage.\n");
      return cli::kExitBadInput;
    }
    try {
      o.algorithm = parse_algorithm(algorithm);
      o.agent.hidden = parse_list("--hidden", hidden);
      o.agent.discrete_policy = parse_discrete_policy(discrete_policy);
      o.agent.entropy_scope = parse_entropy_scope(entropy_scope);
      o.agent.std = parse_std(std_param);
      o.agent.critic = parse_critic(critic);
      if (time_limit != "bootstrap" && time_limit != "terminal")
        throw std::invalid_argument(fmt::format("unknown --time-limit '{}' (bootstrap, terminal)", time_limit));
      o.time_limit_terminal = time_limit == "terminal";
      if (o.agent.critic == CriticKind::sac_v1 && o.algorithm == Algorithm::ap_ac)
        throw std::invalid_argument("--critic sac-v1 is for the baselines; ap-ac has L heads and twin Q");
    } catch (const std::exception& e) {
      fmt::print(stderr, "apac-train: error: {}\n", e.what());
      return cli::kExitBadInput;
    }
    o.agent.alpha = alpha;
    o.gamma = gamma;
    EnvFactory factory;
    try {
      factory = task_factory(task, task_settings);
      if (!persistence.empty()) {
        std::vector<std::uint32_t> c;
        for (auto v : parse_list("--persistence", persistence)) c.push_back(static_cast<std::uint32_t>(v));
        factory = with_persistence(std::move(factory), std::move(c));
      }
    } catch (const std::exception& e) {  // invalid_argument, CLI::ValidationError
      if (dynamic_cast<const InputError*>(&e)) throw;
      fmt::print(stderr, "apac-train: error: {}\n", e.what());
      return cli::kExitBadInput;
    }
    torch::set_num_threads(static_cast<int>(threads));
    if (!evaluate_policy.empty()) {
      std::optional<std::uint64_t> seed;
      if (app.count("--seed") > 0) seed = o.seed;
      return replay(evaluate_policy, factory, episodes, seed, gamma, csv, trajectory, quiet);
    }
    o.checkpoint_buffer = !no_buffer;
    o.policy = policy_file;
    if (o.policy.empty() && !csv.empty())
      o.policy = (csv.ends_with(".csv") ? csv.substr(0, csv.size() - 4) : csv) + ".policy";
    cli::install_signal_handlers();

    std::string table = csv_header();
    TrainCallbacks cb;
    cb.stop = cli::stop_flag();
    // Tabular tasks: the exact objective of the greedy policy in every row.
    if (auto probe = factory(); auto* tabular = dynamic_cast<TabularEnv*>(probe.get()))
      if (o.algorithm != Algorithm::sac_l)
        cb.exact_objective = [env = *tabular](Agent& agent) { return exact_greedy_objective(agent, env); };
    bool shown = false;
    // A self-overwriting line is for a terminal; logs and pipes get the evaluation lines only.
    const bool show_progress = !quiet && (force_progress || isatty(STDERR_FILENO));
    cb.on_progress = [&](const TrainProgress& p) {
      if (!show_progress) return;
      fmt::print(stderr, "\r{} {} seed {}: step {}/{} {:.0f} steps/s last return {:.2f} ETA {:.0f} s\033[K",
                 task, algorithm, o.seed, p.step, p.total, p.steps_per_second, p.last_return,
                 p.eta_seconds);
      shown = true;
    };
    cb.on_evaluation = [&](const EvaluationRecord& e) {
      table += csv_row(e);
      if (!csv.empty()) write_file_atomic(csv, table);
      if (!quiet) {
        if (shown) fmt::print(stderr, "\n");
        shown = false;
        fmt::print(stderr, "eval at {}: return {:.2f} ± {:.2f} (discounted {:.4f}{})\n", e.step,
                   e.return_mean, e.return_std, e.discounted_mean,
                   e.exact_objective ? fmt::format(", exact {:.6f}", *e.exact_objective) : "");
      }
    };
    TrainResult result;
    try {
      result = train(factory, o, cb);
    } catch (const std::invalid_argument& e) {  // a checkpoint of another run
      fmt::print(stderr, "apac-train: error: {}\n", e.what());
      return cli::kExitBadInput;
    } catch (const c10::Error& e) {  // writing the checkpoint or the policy
      fmt::print(stderr, "apac-train: error: cannot write {} or {}: {}\n", o.checkpoint, o.policy,
                 e.what_without_backtrace());
      return cli::kExitFailure;
    }
    if (shown) fmt::print(stderr, "\n");
    if (csv.empty()) fmt::print("{}", table);
    if (result.interrupted) return cli::interrupted_exit();
    if (!quiet)
      fmt::print(stderr, "{} steps in {:.1f} s ({:.0f} steps/s)\n", result.steps, result.seconds,
                 static_cast<double>(result.steps) / std::max(result.seconds, 1e-9));
    return cli::kExitSolved;
  });
}
