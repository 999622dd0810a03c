// load_model streams fa-mdp/1 documents: rules are read as the parser completes each one and
// are then dropped. These check that the order of the top-level keys does not change the
// model, and that the rules are not held as a document.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"
#include "reference.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using namespace apsolve;
using nlohmann::ordered_json;

// The written model's document with its top-level keys in the given order.
void write_ordered(const Model& m, const std::vector<std::string>& order, const fs::path& path) {
  const nlohmann::json doc = model_to_json(m);
  ordered_json out = ordered_json::object();
  for (const std::string& key : order) out[key] = ordered_json::parse(doc.at(key).dump());
  std::ofstream(path) << out.dump();
}


}  // namespace

TEST_CASE("streaming load: any order of the top-level keys gives the same model") {
  RandomOptions ro;
  ro.states = 40, ro.sizes = {2, 3}, ro.persistence = {1, 2}, ro.successors = 4;
  ro.uniform_initial = true;
  const Model m = make_random(ro);
  support::TempDir dir("streaming");
  const std::vector<std::vector<std::string>> orders = {
      // the rules last (what apsolve writes): streamed
      {"format", "name", "description", "discount", "states", "factors", "initial", "transitions"},
      // name, description and initial after the rules: streamed, read at the end
      {"format", "discount", "states", "factors", "transitions", "initial", "name", "description"},
      // a required key after the rules: the rules stay in the document, read at the end
      {"transitions", "format", "name", "description", "discount", "states", "factors", "initial"},
      {"format", "discount", "factors", "transitions", "states", "initial", "name", "description"}};
  int n = 0;
  for (const auto& order : orders) {
    INFO("order ", n);
    const fs::path path = dir.path / ("m" + std::to_string(n++) + ".json");
    write_ordered(m, order, path);
    CHECK(ref::model_differences(load_model(path), m) == "");
  }
}

TEST_CASE("streaming load: rule errors keep their pointers, and header errors come first") {
  RandomOptions ro;
  ro.states = 6, ro.sizes = {2}, ro.persistence = {1}, ro.successors = 2;
  nlohmann::json doc = model_to_json(make_random(ro));
  doc["transitions"][4]["next"] = {{"0", 0.5}, {"1", -0.5}};
  support::TempDir dir("streaming-errors");
  const fs::path path = dir.path / "bad.json";
  std::ofstream(path) << doc.dump();
  try {
    load_model(path);
    FAIL("accepted");
  } catch (const InputError& e) {
    CHECK(e.pointer() == "/transitions/4/next/1");
    CHECK(e.problem() == "a probability must not be negative, got -0.5");
  }
  doc["discount"] = 1.5;  // before the rules in the file: reported although a rule is bad too
  std::ofstream(path) << doc.dump();
  try {
    load_model(path);
    FAIL("accepted");
  } catch (const InputError& e) {
    CHECK(e.pointer() == "/discount");
  }
}

TEST_CASE("streaming load: the rules never count as a document against the memory limit") {
  RandomOptions ro;
  ro.states = 2000, ro.sizes = {2, 3}, ro.persistence = {1, 2}, ro.successors = 10;
  const Model m = make_random(ro);
  support::TempDir dir("streaming-memory");
  const fs::path path = dir.path / "m.json";
  write_model(m, path);
  // The whole document would need far more than the model; loading needs about the model.
  const std::uint64_t limit = 3 * m.bytes() + m.states.size() * 64;
  CHECK_THROWS_AS(read_document(path, limit), ResourceError);
  CHECK(ref::model_differences(load_model(path, {limit}), m) == "");
}

TEST_CASE("streaming write: write_model's JSON is write_document's text of model_to_json") {
  RandomOptions ro;
  ro.states = 50, ro.sizes = {2, 3}, ro.persistence = {1, 2}, ro.successors = 3;
  RandomOptions tiny;
  tiny.states = 1, tiny.sizes = {1}, tiny.persistence = {1}, tiny.successors = 1;
  TrafficOptions to;
  to.rows = 1, to.cols = 2, to.persistence = {2, 3};
  PortfolioOptions po;
  support::TempDir dir("streaming-write");
  for (const Model& m : {make_figure1(), make_random(ro), make_random(tiny), make_traffic(to),
                         make_portfolio(po)}) {
    INFO("model ", m.name, " with ", m.transitions.num_rows(), " rows");
    write_model(m, dir.path / "streamed.json");
    write_document(model_to_json(m), dir.path / "document.json");
    std::ifstream a(dir.path / "streamed.json"), b(dir.path / "document.json");
    const std::string sa(std::istreambuf_iterator<char>(a), {}), sb(std::istreambuf_iterator<char>(b), {});
    CHECK(sa.size() > 100);
    CHECK(sa == sb);
    CHECK(ref::model_differences(load_model(dir.path / "streamed.json"), m) == "");
  }
  CHECK(dir.entries() == std::vector<std::string>{"document.json", "streamed.json"});
}

TEST_CASE("streaming load: agrees with the document reader on every shipped and bad model") {
  // Same model, or the same pointer and message, file by file (JSON, CBOR, MessagePack).
  std::vector<fs::path> files;
  for (const char* dir : {"models", "tests/bad-models"})
    for (const auto& e : fs::directory_iterator(fs::path(APSOLVE_SOURCE_DIR) / dir))
      if (e.path().filename() != "expected.json" && encoding_for(e.path()) != Encoding::binary)
        files.push_back(e.path());
  std::sort(files.begin(), files.end());
  int loaded = 0, refused = 0;
  for (const fs::path& file : files) {
    INFO("file ", file.string());
    std::optional<Model> a, b;
    std::string ea, eb;
    try {
      a = load_model(file);
    } catch (const InputError& e) {
      ea = e.what();
    } catch (const ResourceError& e) {
      ea = std::string("resource: ") + e.what();
    }
    try {
      b = model_from_json(read_document(file), file.string());
    } catch (const InputError& e) {
      eb = e.what();
    } catch (const ResourceError& e) {
      eb = std::string("resource: ") + e.what();
    }
    CHECK(ea == eb);
    REQUIRE(a.has_value() == b.has_value());
    if (a) {
      CHECK(ref::model_differences(*a, *b) == "");
      ++loaded;
    } else {
      ++refused;
    }
  }
  CHECK(loaded >= 3);
  CHECK(refused >= 80);
}
