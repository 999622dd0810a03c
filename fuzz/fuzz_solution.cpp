// libFuzzer harness for the ap-solution/1 reader, checked against the Figure-1 model
// (4 states, two factors, L = 6). Bytes are parsed as APSOLVE_FUZZ_ENCODING, under the shared
// ladder (harness.hpp). A solution that reads must survive the writer and read again with the
// same policy and values. The streamed reader (load_solution, from a file of the same bytes)
// must accept what the tree reader accepts, with the same solution, and refuse what it refuses.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"
#include "harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace apsolve;
  constexpr const char* kName = "fuzz_solution";
  // The file's ending selects the streamed reader's encoding.
  constexpr const char* kEnding = APSOLVE_FUZZ_ENCODING == Encoding::cbor      ? ".cbor"
                                  : APSOLVE_FUZZ_ENCODING == Encoding::msgpack ? ".msgpack"
                                                                               : ".json";
  static const Model model = make_figure1();
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  const auto solution = fuzz::load_or_refuse(kName, "reading", [&] {
    return solution_from_json(parse_document(bytes, APSOLVE_FUZZ_ENCODING, "input"), "input", model);
  });
  static const struct Scratch {  // one file per process, removed at exit
    std::filesystem::path path =
        std::filesystem::temp_directory_path() / ("fuzz_solution-" + std::to_string(::getpid()) + kEnding);
    ~Scratch() { std::filesystem::remove(path); }
  } scratch;
  const std::filesystem::path& file = scratch.path;
  std::filesystem::remove(file);  // a new file: one rewritten after truncation makes ext4 flush it at close
  std::ofstream(file, std::ios::binary) << bytes;
  const auto streamed = fuzz::load_or_refuse(kName, "streaming", [&] {
    return load_solution(file, model);  // the default limit, as parse_document above
  });
  if (streamed.has_value() != solution.has_value())
    fuzz::fail(kName, solution ? "the streamed reader refused what the tree accepts" : "the streamed reader accepted what the tree refuses");
  if (streamed && (streamed->values != solution->values || streamed->policy.actions != solution->policy.actions ||
                   streamed->extra != solution->extra))
    fuzz::fail(kName, "the streamed reader read a different solution");
  if (!solution) return 0;
  fuzz::must_not_throw(kName, "writing and reading back", [&] {
    const Solution again = solution_from_json(solution_to_json(*solution, model), "written", model);
    if (again.values != solution->values || again.policy.actions != solution->policy.actions)
      fuzz::fail(kName, "the written solution reads back differently");
  });
  return 0;
}
