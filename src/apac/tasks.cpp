#include "apsolve/apac/tasks.hpp"

#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "apsolve/apac/tabular_env.hpp"
#include "apsolve/format.hpp"
#if __has_include("apsolve/apac/mujoco_tasks.hpp")
#include "apsolve/apac/mujoco_tasks.hpp"
#define APSOLVE_HAVE_MUJOCO_TASKS 1
#endif
#ifdef APSOLVE_WITH_SUMO_TASK
#include "apsolve/apac/sumo_task.hpp"
#endif

namespace apsolve::apac {
namespace {

bool is_model_path(const std::string& task) {
  for (const char* ext : {".json", ".cbor", ".msgpack"})
    if (task.size() > std::string(ext).size() && task.ends_with(ext)) return true;
  return false;
}

// Forwards everything to the task but its action space, whose persistences are replaced.
class PersistenceOverride final : public Env {
public:
  PersistenceOverride(std::unique_ptr<Env> inner, const std::vector<std::uint32_t>& c)
      : inner_(std::move(inner)) {
    auto factors = inner_->action_space().factors();
    if (c.size() != factors.size())
      throw std::invalid_argument(fmt::format("--persistence: {} values for {} action factors",
                                              c.size(), factors.size()));
    for (std::size_t k = 0; k < c.size(); ++k) factors[k].persistence = c[k];
    space_ = ActionSpace(std::move(factors));
  }
  std::string name() const override { return inner_->name(); }
  std::uint32_t observation_size() const override { return inner_->observation_size(); }
  const ActionSpace& action_space() const override { return space_; }
  std::uint32_t max_episode_steps() const override { return inner_->max_episode_steps(); }
  double discount() const override { return inner_->discount(); }
  void seed(std::uint64_t seed) override { inner_->seed(seed); }
  void reset(std::span<float> observation) override { inner_->reset(observation); }
  StepResult step(std::span<const float> action, std::span<float> observation) override {
    return inner_->step(action, observation);
  }

private:
  std::unique_ptr<Env> inner_;
  ActionSpace space_;
};

}  // namespace

EnvFactory with_persistence(EnvFactory make_env, std::vector<std::uint32_t> persistence) {
  PersistenceOverride probe(make_env(), persistence);  // wrong sizes fail now
  return [make_env = std::move(make_env), persistence = std::move(persistence)] {
    return std::make_unique<PersistenceOverride>(make_env(), persistence);
  };
}

std::vector<std::string> builtin_task_names() {
  std::vector<std::string> names;
#ifdef APSOLVE_HAVE_MUJOCO_TASKS
  names = mujoco_task_names();
#endif
#ifdef APSOLVE_WITH_SUMO_TASK
  names.push_back("sumo-2x2");
#endif
  return names;
}

EnvFactory task_factory(const std::string& task, const TaskSettings& settings) {
  const bool sumo_settings =
      settings.decision_seconds || settings.yellow_seconds || settings.sumo_scenario;
  if (sumo_settings && task != "sumo-2x2")
    throw std::invalid_argument(fmt::format(
        "--decision-seconds, --yellow-seconds and --sumo-scenario apply to sumo-2x2 only, "
        "not '{}'",
        task));
  std::string path = task.starts_with("tabular:") ? task.substr(8) : task;
  if (task.starts_with("tabular:") || is_model_path(task)) {
    auto model = std::make_shared<const Model>(load_model(path));
    TabularEnv probe(*model);  // refuses an unusable model now, not in the training loop
    return [model] { return std::make_unique<TabularEnv>(*model); };
  }
#ifdef APSOLVE_HAVE_MUJOCO_TASKS
  for (const auto& name : mujoco_task_names())
    if (name == task) {
      make_mujoco_task(task);  // a missing or broken MJCF file fails here
      return [task] { return make_mujoco_task(task); };
    }
#endif
#ifdef APSOLVE_WITH_SUMO_TASK
  if (task == "sumo-2x2") {
    SumoTaskOptions o;
    if (settings.sumo_scenario) o.scenario = parse_sumo_scenario(*settings.sumo_scenario);
    o.decision_seconds = settings.decision_seconds.value_or(o.decision_seconds);
    o.yellow_seconds = settings.yellow_seconds.value_or(o.yellow_seconds);
    make_sumo_task(o);  // bad options or a missing or failing SUMO fail here
    return [o] { return make_sumo_task(o); };
  }
#endif
  throw std::invalid_argument(fmt::format(
      "unknown task '{}': one of {} or an fa-mdp/1 model file (.json, .cbor, .msgpack)", task,
      fmt::join(builtin_task_names(), ", ")));
}

}  // namespace apsolve::apac
