// The bad-model corpus (tests/bad-models/, listed with what is expected in expected.json):
// apsolve, run as a user runs it, must refuse every file with exit status 2 and one line on
// stderr naming the file, the JSON Pointer and the problem, promptly, and must write nothing
// (no result, no temporary file). Files that parse are also checked as CBOR and MessagePack.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include "apsolve/format.hpp"
#include "test_support.hpp"

#ifdef APSOLVE_CLI
extern char** environ;

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kCorpus = fs::path(APSOLVE_SOURCE_DIR) / "tests" / "bad-models";

struct Run {
  int status = -1;
  std::string err;
  double seconds = 0;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Runs argv with stdout and stderr sent to files in `scratch` (no shell: names may hold anything).
Run run(const std::vector<std::string>& args, const fs::path& scratch) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const std::string out = (scratch / "stdout").string(), err = (scratch / "stderr").string();
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const auto t0 = std::chrono::steady_clock::now();
  pid_t pid = 0;
  Run r;
  if (posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ) == 0) {
    int ws = 0;
    if (waitpid(pid, &ws, 0) == pid && WIFEXITED(ws)) r.status = WEXITSTATUS(ws);
  }
  posix_spawn_file_actions_destroy(&fa);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.err = slurp(err);
  return r;
}

// One file through apsolve: status 2, one line naming file and pointer, nothing written.
// An explicit model's companion file (a case with "model" and "option") is given with its
// option beside the case's "model", and the message names the companion.
void check_refused(const fs::path& model, const json& expected) {
  support::TempDir scratch("bad-model");
  const fs::path outdir = scratch.path / "out dir";
  fs::create_directories(outdir);
  std::vector<std::string> args{APSOLVE_CLI, model.string()};
  if (expected.contains("model"))
    args = {APSOLVE_CLI, (kCorpus / expected.at("model").get<std::string>()).string(),
            expected.at("option").get<std::string>(), model.string()};
  for (const char* a : {"-q", "--output"}) args.emplace_back(a);
  args.push_back((outdir / "result.json").string());
  const Run r = run(args, scratch.path);
  INFO("file: ", model.string());
  INFO("stderr: ", r.err);
  CHECK(r.status == expected.at("status").get<int>());
  CHECK(r.err.starts_with("error: "));
  CHECK(r.err.find(model.string()) != std::string::npos);
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  // A null pointer: the problem has no one place (a parse position, a memory estimate).
  const json& pointer = expected.at("pointer");
  if (pointer.is_string()) {
    const std::string p = pointer.get<std::string>();
    CHECK(r.err.starts_with("error: " + model.string() + ": at " + (p.empty() ? "/" : p) + ": "));
  }
  CHECK(r.err.find(expected.at("message").get<std::string>()) != std::string::npos);
  CHECK(fs::is_empty(outdir));  // neither the result nor a temporary file
  CHECK(r.seconds < 10.0);      // refusals come at once, sizes included
}

json manifest() { return json::parse(slurp(kCorpus / "expected.json")); }

}  // namespace

TEST_CASE("bad models: the corpus covers at least 40 failure classes, each file listed once") {
  const json m = manifest();
  std::vector<std::string> listed;
  for (const json& c : m.at("cases")) listed.push_back(c.at("file").get<std::string>());
  CHECK(listed.size() >= 40);
  std::vector<std::string> present;
  for (const auto& e : fs::directory_iterator(kCorpus))
    if (e.path().filename() != "expected.json") present.push_back(e.path().filename().string());
  std::sort(listed.begin(), listed.end());
  std::sort(present.begin(), present.end());
  CHECK(std::adjacent_find(listed.begin(), listed.end()) == listed.end());
  for (const json& c : m.at("cases"))  // explicit models that companions are checked with
    if (c.contains("model") && !std::binary_search(listed.begin(), listed.end(), c.at("model").get<std::string>())) {
      listed.push_back(c.at("model").get<std::string>());
      std::sort(listed.begin(), listed.end());
    }
  CHECK(listed == present);
}

TEST_CASE("bad models: apsolve refuses each with status 2, file, pointer and problem") {
  const json m = manifest();
  for (json c : m.at("cases")) {
    c["status"] = m.at("status");
    check_refused(kCorpus / c.at("file").get<std::string>(), c);
  }
}

TEST_CASE("bad models: the same documents as CBOR and MessagePack are refused the same way") {
  const json m = manifest();
  support::TempDir converted("bad-model-variants");
  int checked = 0;
  for (json c : m.at("cases")) {
    if (!c.at("variants").get<bool>()) continue;
    c["status"] = m.at("status");
    const fs::path source = kCorpus / c.at("file").get<std::string>();
    const json doc = apsolve::read_document(source);
    for (const char* ending : {".cbor", ".msgpack"}) {
      const fs::path variant = converted.path / (source.stem().string() + ending);
      apsolve::write_document(doc, variant);
      check_refused(variant, c);
      ++checked;
    }
  }
  CHECK(checked >= 60);
}

TEST_CASE("bad models: 10^12 states are refused at once with the memory they would need") {
  support::TempDir scratch("bad-model-size");
  const fs::path model = kCorpus / "states-10e12.json";
  const Run r = run({APSOLVE_CLI, model.string(), "-q"}, scratch.path);
  INFO("stderr: ", r.err);
  CHECK(r.status == 2);
  CHECK(r.err.find("1000000000000 states exceed the limit") != std::string::npos);
  CHECK(r.err.find("would need at least 65.48 TiB") != std::string::npos);  // 72 bytes a state
  CHECK(r.seconds < 5.0);
}
#endif
