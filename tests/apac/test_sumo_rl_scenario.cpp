// The sumo-rl scenario of the SUMO task (docs/sumo-task.md, "The sumo-rl scenario"): the
// generated network read back from its net.xml (geometry, links, signal programs), the
// demand's insertion rate, the warm-up, the minimum green held against an agent that asks to
// switch every step, and the maximum green that forces nothing (as in SUMO-RL).
#include <doctest/doctest.h>

#ifdef APSOLVE_WITH_SUMO_TASK
#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "apsolve/apac/sumo_task.hpp"

namespace {

using apsolve::apac::Env;
using apsolve::apac::make_sumo_task;
using apsolve::apac::SumoScenario;
using apsolve::apac::SumoTask;
using apsolve::apac::SumoTaskOptions;

using Element = std::map<std::string, std::string>;

SumoTaskOptions sumo_rl() {
  SumoTaskOptions o;
  o.scenario = SumoScenario::sumo_rl;
  return o;
}

SumoTask& task_of(Env& env) {
  auto* task = dynamic_cast<SumoTask*>(&env);
  REQUIRE(task != nullptr);
  return *task;
}

std::string read_text(const std::string& path) {
  std::ifstream f(path);
  REQUIRE(f.good());
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// The attributes of every <tag ...> in `xml`, in document order.
std::vector<Element> elements(const std::string& xml, const std::string& tag) {
  std::vector<Element> out;
  const std::regex element("<" + tag + "\\s([^>]*)>");
  const std::regex attribute("([\\w.:-]+)=\"([^\"]*)\"");
  for (std::sregex_iterator e(xml.begin(), xml.end(), element), end; e != end; ++e) {
    Element attrs;
    const std::string body = (*e)[1];
    for (std::sregex_iterator a(body.begin(), body.end(), attribute); a != end; ++a)
      attrs[(*a)[1]] = (*a)[2];
    out.push_back(std::move(attrs));
  }
  return out;
}

// Setting s of every junction, one-hot.
std::vector<float> all(std::uint32_t setting) {
  std::vector<float> a(16, 0.0f);
  for (std::uint32_t k = 0; k < 4; ++k) a[4 * k + setting] = 1.0f;
  return a;
}

std::vector<float> per_junction(const std::vector<std::uint32_t>& settings) {
  std::vector<float> a(16, 0.0f);
  for (std::uint32_t k = 0; k < 4; ++k) a[4 * k + settings[k]] = 1.0f;
  return a;
}

const std::vector<std::string> kGreens{"GGrrrrGGrrrr", "rrGrrrrrGrrr", "rrrGGrrrrGGr",
                                       "rrrrrGrrrrrG"};

}  // namespace

TEST_CASE("sumo-rl: the generated network has SUMO-RL's 2x2grid geometry, links and programs") {
  auto env = make_sumo_task(sumo_rl());
  SumoTask& task = task_of(*env);
  const std::string net = read_text(task.work_dir() + "/grid.net.xml");
  // Junctions 1, 2, 5, 6 (the authors' ts_ids, factor order) 150 m apart.
  const std::map<std::string, std::pair<double, double>> at{
      {"1", {300, 600}}, {"2", {450, 600}}, {"5", {300, 450}}, {"6", {450, 450}}};
  CHECK(env->name() == "SUMO-2x2-sumo-rl");
  CHECK(task.scenario() == SumoScenario::sumo_rl);
  CHECK(env->observation_size() == 84);
  CHECK(env->action_space().width() == 16);
  const std::vector<std::string> order{"1", "2", "5", "6"};
  for (std::uint32_t k = 0; k < 4; ++k) CHECK(task.junction_id(k) == order[k]);
  int signals = 0, dead_ends = 0;
  for (const auto& j : elements(net, "junction")) {
    if (j.at("type") == "traffic_light") {
      ++signals;
      REQUIRE(at.contains(j.at("id")));
      CHECK(std::stod(j.at("x")) == doctest::Approx(at.at(j.at("id")).first));
      CHECK(std::stod(j.at("y")) == doctest::Approx(at.at(j.at("id")).second));
    } else if (j.at("type") == "dead_end") {
      ++dead_ends;
    }
  }
  CHECK(signals == 4);
  CHECK(dead_ends == 8);
  // 24 edges of 2 lanes at 13.89 m/s; SUMO-RL's lanes are 133.90 m between junctions and
  // 141.95 m to a road end.
  int lanes = 0;
  for (const auto& lane : elements(net, "lane")) {
    const std::string& id = lane.at("id");
    if (id.starts_with(":")) {
      CHECK(std::stod(lane.at("speed")) == doctest::Approx(13.89));  // no turn-speed limit
      continue;
    }
    ++lanes;
    CAPTURE(id);
    CHECK(std::stod(lane.at("speed")) == doctest::Approx(13.89));
    const bool inner = id[id.size() - 3] == '2';  // segment 2: between the junctions
    CHECK(std::abs(std::stod(lane.at("length")) - (inner ? 133.90 : 141.95)) < 0.2);
  }
  CHECK(lanes == 48);
  // 12 links per junction: approaches north, east, south, west; per approach a right turn and
  // straight on from lane 0, a left turn from lane 1.
  std::map<std::string, int> links;
  for (const auto& c : elements(net, "connection")) {
    if (!c.contains("tl")) continue;
    ++links[c.at("tl")];
    const int index = std::stoi(c.at("linkIndex"));
    CAPTURE(index);
    CHECK(c.at("dir") == std::string(1, "rsl"[index % 3]));
    CHECK(c.at("fromLane") == (index % 3 == 2 ? "1" : "0"));
    CHECK(c.at("toLane") == c.at("fromLane"));
  }
  for (const auto& id : order) CHECK(links[id] == 12);
  // The authors' program: each green 32 s, then its yellow 2 s.
  for (const auto& id : order) {
    const auto begin = net.find("<tlLogic id=\"" + id + "\"");
    REQUIRE(begin != std::string::npos);
    const auto phases = elements(net.substr(begin, net.find("</tlLogic>", begin) - begin), "phase");
    REQUIRE(phases.size() == 8);
    for (std::size_t p = 0; p < 8; ++p) {
      std::string state = kGreens[p / 2];
      if (p % 2 == 1)
        for (char& c : state) c = c == 'G' ? 'y' : c;
      CHECK(phases[p].at("state") == state);
      CHECK(phases[p].at("duration") == (p % 2 == 0 ? "32" : "2"));
    }
  }
  // The route file: SUMO-RL's four through flows, 0.1 vehicles per second each.
  const auto flows = elements(read_text(task.work_dir() + "/grid.rou.xml"), "flow");
  REQUIRE(flows.size() == 4);
  const std::vector<std::pair<std::string, std::string>> ends{
      {"-h11", "-h13"}, {"-h21", "-h23"}, {"-v11", "-v13"}, {"-v21", "-v23"}};
  for (std::size_t i = 0; i < 4; ++i) {
    CHECK(flows[i].at("from") == ends[i].first);
    CHECK(flows[i].at("to") == ends[i].second);
    CHECK(flows[i].at("probability") == "0.1");
  }
}

TEST_CASE("sumo-rl: the warm-up runs the program for 120 s; settings are its green phases") {
  auto env = make_sumo_task(sumo_rl());
  SumoTask& task = task_of(*env);
  env->seed(4);
  std::vector<float> obs(84);
  env->reset(obs);
  CHECK(task.simulation_time() == 120.0);
  CHECK(task.vehicles_in_network() > 10);  // about 0.4 * 120 inserted, few arrived yet
  // 120 s into the 136 s cycle is 18 s into the fourth green (east-west left turns).
  for (std::uint32_t k = 0; k < 4; ++k) {
    CHECK(task.light_setting(k) == 3);
    CHECK(task.signal_in_sumo(k) == kGreens[3]);
    CHECK(obs[k * SumoTask::kJunctionObservation + 3] == 1.0f);
  }
  // Setting s shows green phase s, after the 2 s yellow of the one it leaves.
  const std::vector<std::uint32_t> settings{0, 1, 2, 3};
  for (int t = 0; t < 10; ++t) env->step(per_junction(settings), obs);  // past the minimum green
  for (std::uint32_t k = 0; k < 4; ++k) CHECK(task.signal_in_sumo(k) == kGreens[k]);
}

TEST_CASE("sumo-rl: the demand inserts 4 x 360 vehicles per hour") {
  auto env = make_sumo_task(sumo_rl());
  SumoTask& task = task_of(*env);
  env->seed(7);
  std::vector<float> obs(84);
  env->reset(obs);
  // Through greens north-south and east-west in turn, 30 s each: no entry road backs up.
  const int decisions = 600;  // 1800 s
  for (int t = 0; t < decisions; ++t) env->step(all((t / 10) % 2 == 0 ? 0 : 2), obs);
  const double seconds = decisions * 3.0;
  std::uint64_t total = 0;
  REQUIRE(task.departures().size() == 4);
  for (const auto& [flow, n] : task.departures()) {
    CAPTURE(flow);
    // Binomial(1800, 0.1): mean 180, sd 12.7; 4 sd either side.
    CHECK(std::abs(double(n) - 0.1 * seconds) < 51.0);
    total += n;
  }
  const double per_hour = total / seconds * 3600.0;
  MESSAGE("sumo-rl: " << total << " vehicles in " << seconds << " s = " << per_hour << "/h");
  CHECK(std::abs(per_hour - 1440.0) < 4 * 3600.0 * std::sqrt(4 * seconds * 0.09) / seconds);
}

TEST_CASE("sumo-rl: a change is held for the minimum green, 3 c_k s, and none in the paper's") {
  // Independent model of the rule: a request is granted once `min` seconds have passed since
  // the last change (0 at reset), each decision lasting 3 s.
  const auto expected_changes = [](std::uint32_t min, int steps) {
    std::vector<bool> changed;
    std::uint32_t elapsed = 0;
    for (int t = 0; t < steps; ++t) {
      const bool c = elapsed >= min;
      if (c) elapsed = 0;
      elapsed += 3;
      changed.push_back(c);
    }
    return changed;
  };
  struct Case {
    SumoTaskOptions options;
    std::array<std::uint32_t, 4> min;
  };
  SumoTaskOptions custom = sumo_rl();
  custom.min_green_seconds = std::array<std::uint32_t, 4>{12, 0, 3, 7};
  SumoTaskOptions paper;
  const std::vector<Case> cases{{sumo_rl(), {6, 9, 9, 6}}, {custom, {12, 0, 3, 7}},
                                {paper, {0, 0, 0, 0}}};
  for (const auto& c : cases) {
    CAPTURE(c.min[0]);
    auto env = make_sumo_task(c.options);
    SumoTask& task = task_of(*env);
    std::vector<float> obs(84);
    env->reset(obs);
    const int steps = 24;
    std::array<std::vector<bool>, 4> changed;
    for (int t = 0; t < steps; ++t) {
      std::vector<std::uint32_t> ask(4), before(4);
      for (std::uint32_t k = 0; k < 4; ++k) {
        before[k] = task.light_setting(k);
        ask[k] = (before[k] + 1) % 4;  // always another setting
      }
      env->step(per_junction(ask), obs);
      for (std::uint32_t k = 0; k < 4; ++k) {
        const bool c_k = task.light_setting(k) != before[k];
        if (c_k) CHECK(task.light_setting(k) == ask[k]);
        changed[k].push_back(c_k);
      }
    }
    for (std::uint32_t k = 0; k < 4; ++k) {
      CAPTURE(k);
      CHECK(changed[k] == expected_changes(c.min[k], steps));
    }
  }
}

TEST_CASE("sumo-rl: no maximum green forces a change; 30 s saturates the observed elapsed time") {
  auto env = make_sumo_task(sumo_rl());
  SumoTask& task = task_of(*env);
  std::vector<float> obs(84);
  env->reset(obs);
  double last = 1.0;
  for (int t = 0; t < 40; ++t) {  // 120 s, four times the authors' max_green
    last = env->step(all(3), obs).reward;  // the setting the warm-up left: never a change
    for (std::uint32_t k = 0; k < 4; ++k) {
      CHECK(task.light_setting(k) == 3);
      CHECK(task.light_elapsed(k) == 3u * (t + 1));
      CHECK(obs[k * SumoTask::kJunctionObservation + 4] ==
            doctest::Approx(std::min(1.0, 3.0 * (t + 1) / 30.0)));
    }
  }
  for (std::uint32_t k = 0; k < 4; ++k) CHECK(task.signal_in_sumo(k) == kGreens[3]);
  // Left-turn greens only, and the flows go straight on: the queues wait, 1/W falls.
  double expected = 1.0;
  for (std::uint32_t k = 0; k < 4; ++k) {
    const double w = task.junction_waiting_time(k);
    CHECK(w > 0.0);
    expected = std::min(expected, std::min(1.0, 1.0 / w));
  }
  CHECK(last == doctest::Approx(expected));
  CHECK(last < 0.01);
}

#endif  // APSOLVE_WITH_SUMO_TASK
