// libFuzzer harness for the ap-solution/1 reader, checked against the Figure-1 model
// (4 states, two factors, L = 6). Bytes are parsed as APSOLVE_FUZZ_ENCODING. InputError is the
// reader's answer to bad input; any other exception is a bug and aborts. A solution that reads
// must survive the writer and read again with the same policy and values.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"

namespace {

[[noreturn]] void bug(const char* stage, const std::exception& e) {
  std::fprintf(stderr, "fuzz_solution: unexpected exception in %s: %s\n", stage, e.what());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace apsolve;
  static const Model model = make_figure1();
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  Solution solution;
  try {
    solution = solution_from_json(parse_document(bytes, APSOLVE_FUZZ_ENCODING, "input"), "input",
                                  model);
  } catch (const InputError&) {
    return 0;
  } catch (const ResourceError&) {
    return 0;
  } catch (const std::exception& e) {
    bug("reading", e);
  }
  try {
    const Solution again = solution_from_json(solution_to_json(solution, model), "written", model);
    if (again.values != solution.values || again.policy.actions != solution.policy.actions) {
      std::fprintf(stderr, "fuzz_solution: the written solution reads back differently\n");
      std::abort();
    }
  } catch (const std::exception& e) {
    bug("writing and reading back", e);
  }
  return 0;
}
