// libFuzzer harnesses for the explicit readers (apsolve/explicit.hpp), under the shared ladder
// (harness.hpp). APSOLVE_FUZZ_DRN: the bytes are one DRN file. Otherwise PRISM's or Storm's
// files: the bytes split at lines "%%" into the .tra, .lab, state rewards, transition rewards
// and .sta (fewer parts: fewer companions). The files are written to a scratch folder of this
// process and read from there, as the readers stream files. A model that loads must survive
// the writer (PRISM's files, or DRN) and read back with the same sizes and rewards.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "apsolve/explicit.hpp"
#include "harness.hpp"

namespace {

namespace fs = std::filesystem;

const fs::path& scratch() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("apsolve-fuzz-explicit-" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

fs::path put(const std::string& name, std::string_view bytes) {
  const fs::path p = scratch() / name;
  std::ofstream(p, std::ios::binary | std::ios::trunc).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return p;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace apsolve;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const apsolve::LoadOptions options{fuzz::kMemoryLimit};
#ifdef APSOLVE_FUZZ_DRN
  constexpr const char* kName = "fuzz_explicit_drn";
  const ExplicitFiles files{put("m.drn", bytes), {}, {}, {}, {}};
  const ExplicitDialect dialect = ExplicitDialect::drn;
#else
  constexpr const char* kName = "fuzz_explicit_tra";
  std::vector<std::string_view> parts;
  for (std::string_view rest = bytes;;) {
    const std::size_t cut = rest.find("\n%%\n");
    parts.push_back(rest.substr(0, cut));
    if (cut == std::string_view::npos || parts.size() == 5) break;
    rest.remove_prefix(cut + 4);
  }
  ExplicitFiles files{put("m.tra", parts[0]), {}, {}, {}, {}};
  fs::path* companions[] = {&files.labels, &files.state_rewards, &files.transition_rewards, &files.states};
  static const char* const kNames[] = {"m.lab", "m.srew", "m.trew", "m.sta"};
  for (std::size_t k = 1; k < parts.size(); ++k) *companions[k - 1] = put(kNames[k - 1], parts[k]);
  const ExplicitDialect dialect = ExplicitDialect::prism;
#endif
  const auto model = fuzz::load_or_refuse(kName, "loading", [&] { return load_explicit_model(files, options); });
  if (!model) return 0;
  fuzz::must_not_throw(kName, "writing and reloading", [&] {
    const fs::path out = scratch() / (dialect == ExplicitDialect::drn ? "w.drn" : "w.tra");
    write_explicit_model(*model, out, dialect);
    ExplicitFiles back{out, {}, {}, {}, {}};
    for (const fs::path& f : explicit_output_files(*model, out, dialect)) {
      if (f.extension() == ".lab") back.labels = f;
      if (f.extension() == ".trew") back.transition_rewards = f;
      if (f.extension() == ".sta") back.states = f;
    }
    const Model again = load_explicit_model(back, options);
    if (again.num_states() != model->num_states() || again.num_actions() != model->num_actions() ||
        again.transitions.value() != model->transitions.value() || again.reward != model->reward ||
        again.available != model->available)
      fuzz::fail(kName, "the written model reads back differently");
  });
  return 0;
}
