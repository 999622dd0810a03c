// libFuzzer harness for the ap-solution/1 reader, checked against the Figure-1 model
// (4 states, two factors, L = 6). Bytes are parsed as APSOLVE_FUZZ_ENCODING, under the shared
// ladder (harness.hpp). A solution that reads must survive the writer and read again with the
// same policy and values.
#include <cstddef>
#include <cstdint>
#include <string>

#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"
#include "harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace apsolve;
  constexpr const char* kName = "fuzz_solution";
  static const Model model = make_figure1();
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  const auto solution = fuzz::load_or_refuse(kName, "reading", [&] {
    return solution_from_json(parse_document(bytes, APSOLVE_FUZZ_ENCODING, "input"), "input", model);
  });
  if (!solution) return 0;
  fuzz::must_not_throw(kName, "writing and reading back", [&] {
    const Solution again = solution_from_json(solution_to_json(*solution, model), "written", model);
    if (again.values != solution->values || again.policy.actions != solution->policy.actions)
      fuzz::fail(kName, "the written solution reads back differently");
  });
  return 0;
}
