// The binary container (docs/formats.md, "Binary container"): the checksum against libxxhash's
// values, exact round trips through memory, mmap and plain reads, the documented layout read
// without the library, and every damage class refused with its pointer and message.
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <doctest/doctest.h>
#include <fmt/format.h>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"
#include "binary_corruptions.hpp"
#include "reference.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using namespace apsolve;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

TEST_CASE("binary container: XXH64 agrees with libxxhash 0.8.1") {
  // Values printed by libxxhash's XXH64(data, n, 0) for bytes (131 i + 7) mod 256.
  const std::pair<std::size_t, std::uint64_t> expected[] = {
      {0, 0xef46db3751d8e999}, {1, 0xa96c7f0ce858bbb7}, {3, 0xbed43740ee6332bb},
      {4, 0xfa212ae44b3bb23d}, {7, 0x2744460dd675d2c0}, {8, 0x994b676b71ce94dd},
      {31, 0x6711d55e306b5d8f}, {32, 0x07f7b8e3bc5d6e25}, {33, 0x09f85eeb4e1cbe9f},
      {63, 0xb7c9968c066cb6a5}, {64, 0x50d4159a0411632e}, {100, 0x9ddada11d3dc2d8f},
      {1000, 0x0bf0bdbcc82eb373}};
  std::string bytes(1000, '\0');
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<char>((i * 131 + 7) % 256);
  for (const auto& [n, h] : expected) {
    INFO("length ", n);
    CHECK(xxh64(bytes.data(), n) == h);
  }
  CHECK(xxh64("abc", 3) == 0x44bc2cf5ad770999);
}

TEST_CASE("binary container: models round-trip exactly through memory, mmap and plain reads") {
  RandomOptions ro;
  ro.states = 300, ro.sizes = {2, 3}, ro.persistence = {1, 3}, ro.successors = 7, ro.seed = 5;
  TrafficOptions to;
  to.rows = 1, to.cols = 2, to.persistence = {2, 3};
  support::TempDir dir("binary");
  int n = 0;
  for (const Model& m : {make_figure1(), make_random(ro), make_traffic(to), corrupt::base_model()}) {
    INFO("model ", m.name);
    ++n;
    const std::string bytes = binary_model_bytes(m);
    CHECK(ref::model_differences(binary_model_from_bytes(bytes, "m.fab"), m) == "");
    const fs::path file = dir.path / (std::to_string(n) + ".fab");
    write_model(m, file);
    CHECK(slurp(file) == bytes);  // deterministic, and the file is the bytes
    CHECK(ref::model_differences(load_model(file), m) == "");
    CHECK(ref::model_differences(load_model(file, {0, nullptr, /*map_file=*/false}), m) == "");
    // Through JSON and back: the same model, so the same bytes.
    write_model(m, dir.path / "m.json");
    CHECK(binary_model_bytes(load_model(dir.path / "m.json")) == bytes);
  }
  CHECK(dir.entries().size() == 5);  // four .fab and m.json, no temporaries left
}

TEST_CASE("binary container: the layout is the documented one") {
  const Model m = corrupt::base_model();
  const std::string b = binary_model_bytes(m);
  CHECK(b.compare(0, 8, "\x89" "FAMDP\r\n") == 0);
  CHECK(corrupt::get<std::uint32_t>(b, 8) == 0x01020304);
  CHECK(corrupt::get<std::uint32_t>(b, 12) == 1);
  CHECK(corrupt::get<std::uint64_t>(b, 16) == b.size());
  CHECK(corrupt::get<std::uint32_t>(b, 24) == 7);
  CHECK(corrupt::get<std::uint64_t>(b, 256) == xxh64(b.data(), 256));
  const std::uint32_t widths[] = {1, 8, 8, 4, 8, 8, 8};
  const std::uint64_t counts[] = {0, 6, 21, 60, 60, 20, 5};
  std::uint64_t end = 264;
  for (int i = 0; i < 7; ++i) {
    INFO("section ", i);
    CHECK(corrupt::get<std::uint32_t>(b, corrupt::entry(i)) == static_cast<std::uint32_t>(i + 1));
    CHECK(corrupt::element(b, i) == widths[i]);
    const std::uint64_t off = corrupt::offset(b, i), bytes = corrupt::count(b, i) * widths[i];
    CHECK(off % 64 == 0);
    CHECK(off >= end);
    if (i > 0) CHECK(corrupt::count(b, i) == counts[i]);
    CHECK(corrupt::get<std::uint64_t>(b, corrupt::entry(i) + 24) == xxh64(b.data() + off, bytes));
    end = off + bytes;
  }
  CHECK(end == b.size());
  // The arrays are the model's, byte for byte, where the table says.
  CHECK(std::memcmp(b.data() + corrupt::offset(b, 3), m.transitions.column().data(), 240) == 0);
  CHECK(std::memcmp(b.data() + corrupt::offset(b, 4), m.transitions.value().data(), 480) == 0);
  CHECK(std::memcmp(b.data() + corrupt::offset(b, 5), m.reward.data(), 160) == 0);
  // The meta document is fa-mdp/1's top level: counted names are written as counts.
  const nlohmann::json meta = nlohmann::json::parse(b.substr(corrupt::offset(b, 0), corrupt::count(b, 0)));
  CHECK(meta.at("format") == "fa-mdp/1");
  CHECK(meta.at("states") == 5);
  CHECK(meta.at("discount") == 0.95);
  CHECK(meta.at("factors").at(1).at("persistence") == 2);
}

TEST_CASE("binary container: every damage class is refused with its pointer and message") {
  const std::string good = binary_model_bytes(corrupt::base_model());
  for (const corrupt::Corruption& c : corrupt::all()) {
    INFO("case ", c.file);
    std::string bad = good;
    c.apply(bad);
    try {
      binary_model_from_bytes(bad, c.file);
      FAIL("accepted");
    } catch (const InputError& e) {
      INFO("message: ", std::string(e.what()));
      CHECK(e.file() == c.file);
      CHECK(e.pointer() == c.pointer);
      CHECK(e.problem().find(c.message) != std::string::npos);
    }
  }
}

TEST_CASE("binary container: every truncation and every flipped byte is bad input, never a crash") {
  const std::string good = binary_model_bytes(corrupt::base_model());
  for (std::size_t n = 0; n < good.size(); ++n)
    CHECK_THROWS_AS(binary_model_from_bytes(std::string_view(good).substr(0, n), "t.fab"), InputError);
  // A flip in a used byte is caught by a checksum (or, in the header checksum itself, by the
  // header's); padding between sections is not covered.
  int refused = 0, accepted = 0;
  for (std::size_t i = 0; i < good.size(); ++i) {
    std::string bad = good;
    bad[i] ^= 0x01;
    try {
      binary_model_from_bytes(bad, "f.fab");
      ++accepted;
    } catch (const InputError&) {
      ++refused;
    }
  }
  std::uint64_t padding = 0, end = 264;
  for (int i = 0; i < 7; ++i) {
    padding += corrupt::offset(good, i) - end;
    end = corrupt::offset(good, i) + corrupt::count(good, i) * corrupt::element(good, i);
  }
  CHECK(static_cast<std::uint64_t>(accepted) == padding);
  CHECK(static_cast<std::uint64_t>(refused) == good.size() - padding);
}

TEST_CASE("binary container: the memory guard refuses before allocating the arrays") {
  RandomOptions ro;
  ro.states = 2000, ro.successors = 20;
  const std::string bytes = binary_model_bytes(make_random(ro));
  CHECK_THROWS_AS(binary_model_from_bytes(bytes, "m.fab", {256 * 1024}), ResourceError);
  CHECK_NOTHROW(binary_model_from_bytes(bytes, "m.fab", {64ull << 20}));
}

TEST_CASE("binary container: documents are refused in it, and the ending selects it") {
  CHECK(encoding_for("m.fab") == Encoding::binary);
  CHECK(encoding_for("m.FAB") == Encoding::binary);
  CHECK_THROWS_AS(parse_document("x", Encoding::binary, "m.fab"), InputError);
  support::TempDir dir("binary-doc");
  CHECK_THROWS_AS(write_document(nlohmann::json::object(), dir.path / "s.fab"), std::runtime_error);
  CHECK(dir.entries().empty());
}

// A file cut short after it was opened: the mapped pages past the new end raise SIGBUS, which
// the reader turns into "changed while it was read" (docs/formats.md, "Concurrent writers").
// Deterministic: BinaryModelFile reads the header when opened and the arrays only later.
TEST_CASE("binary container: a file truncated while mapped is an InputError, not SIGBUS") {
  RandomOptions ro;
  ro.states = 3000, ro.sizes = {2, 3}, ro.successors = 8, ro.seed = 11;
  const Model m = make_random(ro);
  support::TempDir dir("binary-truncated");
  for (const bool map : {true, false}) {
    INFO("map_file ", map);
    const fs::path file = dir.path / "m.fab";
    write_model(m, file);
    const auto size = fs::file_size(file);
    LoadOptions lo;
    lo.map_file = map;
    BinaryModelFile f(file, lo);
    for (const std::uintmax_t keep : {size / 2, std::uintmax_t{4096}}) {
      fs::resize_file(file, keep);
      try {
        (void)f.read_rows(0, m.num_states());
        FAIL("read_rows after the truncation did not throw");
      } catch (const InputError& e) {
        CHECK(e.problem().find("changed while it was read") != std::string::npos);
        CHECK(e.problem().find(std::to_string(size) + " bytes, now " + std::to_string(keep)) != std::string::npos);
      }
      CHECK_THROWS_AS(f.check_whole_arrays(), InputError);
    }
  }
  // Rewritten in place at the same size: the arrays no longer match what was opened.
  const fs::path file = dir.path / "m.fab";
  write_model(m, file);
  BinaryModelFile f(file, {});
  {
    std::fstream io(file, std::ios::in | std::ios::out | std::ios::binary);
    io.seekp(static_cast<std::streamoff>(fs::file_size(file) - 64));
    io.write("XXXXXXXX", 8);
  }
  fs::last_write_time(file, fs::last_write_time(file) + std::chrono::seconds(2));
  CHECK_THROWS_WITH_AS(f.check_whole_arrays(), doctest::Contains("changed while it was read"), InputError);
}

// meta follows the text formats' top level: other keys are ignored; `initial` and
// `transitions`, which the container holds as arrays, are refused rather than ignored.
TEST_CASE("binary container: meta's unknown keys are ignored, initial and transitions refused") {
  Model m = corrupt::base_model();
  m.description = std::string(40, 'x');
  const std::string good = binary_model_bytes(m);
  const std::string desc = "\"description\":\"" + std::string(40, 'x') + "\"";
  const auto with = [&](const std::string& members) {  // same length, so no offset moves
    std::string b = good;
    const std::size_t at = b.find(desc);
    REQUIRE(at != std::string::npos);
    std::string text = members + ",\"description\":\"";
    REQUIRE(text.size() < desc.size());
    text += std::string(desc.size() - text.size() - 1, 'x') + "\"";
    b.replace(at, desc.size(), text);
    corrupt::reseal(b, 0);
    return b;
  };
  Model back = binary_model_from_bytes(with("\"generator\":\"apgen\""), "m.fab");
  back.description = m.description;  // shortened to make room for the key
  CHECK(ref::model_differences(back, m) == "");
  for (const char* key : {"initial", "transitions"}) {
    INFO(key);
    try {
      (void)binary_model_from_bytes(with(fmt::format("\"{}\":[]", key)), "m.fab");
      FAIL("loaded");
    } catch (const InputError& e) {
      CHECK(e.pointer() == fmt::format("/sections/meta/{}", key));
      CHECK(e.problem().find("does not belong in meta") != std::string::npos);
    }
  }
}
