// Writes the binary part of the bad-model corpus: make_bad_binaries tests/bad-models, then
// prints the entries expected.json lists for them.
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "binary_corruptions.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_bad_binaries DIR\n");
    return 2;
  }
  const std::string good = apsolve::binary_model_bytes(corrupt::base_model());
  nlohmann::json cases = nlohmann::json::array();
  for (const corrupt::Corruption& c : corrupt::all()) {
    std::string bad = good;
    c.apply(bad);
    std::ofstream(std::filesystem::path(argv[1]) / c.file, std::ios::binary)
        .write(bad.data(), static_cast<std::streamsize>(bad.size()));
    cases.push_back({{"file", c.file}, {"pointer", c.pointer}, {"message", c.message}, {"variants", false}});
  }
  std::printf("%s\n", cases.dump(1).c_str());
  return 0;
}
