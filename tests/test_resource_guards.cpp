// Memory guards that refuse before allocating: the parsed document's tree is counted while it
// grows (the count is a lower bound of what malloc really hands out, and not far below it),
// and the stationary baselines check their tables against the budget.
#include <malloc.h>

#include <string>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include "apsolve/baselines.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"
#include "test_support.hpp"

using namespace apsolve;

namespace {

std::string model_text(std::uint32_t states) {
  RandomOptions o;
  o.states = states;
  o.sizes = {2, 3};
  o.persistence = {2, 3};
  o.successors = 4;
  return model_to_json(make_random(o)).dump();
}

}  // namespace

TEST_CASE("guards: a document whose parsed tree outgrows the limit is refused while parsing") {
  const std::string text = model_text(200);  // ~100 KB of JSON
  try {
    parse_document(text, Encoding::json, "big.json", 256 * 1024);
    FAIL("no refusal");
  } catch (const ResourceError& e) {
    const std::string msg = e.what();
    CHECK(msg.starts_with("parsing big.json ("));
    CHECK(msg.find("of JSON; stopped at /transitions/") != std::string::npos);
    CHECK(msg.find("the memory limit is 256.00 KiB") != std::string::npos);
    CHECK(e.bytes_needed() > 256 * 1024);
  }
  // load_model streams the rules (each is dropped once read), so the tree never holds them:
  // from a file the same model loads within the limit that refused its document, and a limit
  // below the model's own arrays still refuses.
  support::TempDir dir("guards");
  const auto path = dir.path / "big.cbor";
  write_document(nlohmann::json::parse(text), path);
  CHECK_NOTHROW(load_model(path, {256 * 1024}));
  CHECK_THROWS_AS(load_model(path, {64 * 1024}), ResourceError);
  CHECK_THROWS_AS(read_document(path, 256 * 1024), ResourceError);
}

#if !defined(__SANITIZE_ADDRESS__)
TEST_CASE("guards: the tree's count is a lower bound of the heap it takes, within a factor 2") {
  const std::string text = model_text(300);
  const auto before = mallinfo2().uordblks;
  const nlohmann::json doc = parse_document(text, Encoding::json, "m.json");
  const auto heap = mallinfo2().uordblks - before + text.size();
  CHECK(doc.is_object());
  // Limit = the real heap: the count stays under it. Limit = half of it: the count exceeds it.
  CHECK_NOTHROW(parse_document(text, Encoding::json, "m.json", heap));
  CHECK_THROWS_AS(parse_document(text, Encoding::json, "m.json", heap / 2), ResourceError);
}
#endif

TEST_CASE("guards: naive and stationary check their tables against the budget first") {
  const Model m = make_figure1();
  BaselineOptions tiny;
  tiny.limits.memory_limit = 64;
  for (const char* name : {"naive", "stationary"}) {
    CAPTURE(name);
    try {
      solve_baseline(name, m, tiny);
      FAIL("no refusal");
    } catch (const ResourceError& e) {
      const std::string msg = e.what();
      CHECK(msg.starts_with(std::string(name) + ": the problem would have 4 states, 16 (state, action) rows"));
      CHECK(msg.find("the budget is 64 B") != std::string::npos);
    }
    BaselineOptions enough;
    enough.limits.memory_limit = 1 << 20;
    CHECK_NOTHROW(solve_baseline(name, m, enough));
  }
}
