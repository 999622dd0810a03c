// Documents: encoding by file ending, read errors, and atomic writes that leave either the
// complete new file or nothing at all.
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <doctest/doctest.h>
#include <unistd.h>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using TempDir = support::TempDir;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

TEST_CASE("format: encoding follows the file ending") {
  CHECK(apsolve::encoding_for("a/model.json") == apsolve::Encoding::json);
  CHECK(apsolve::encoding_for("model") == apsolve::Encoding::json);
  CHECK(apsolve::encoding_for("-") == apsolve::Encoding::json);
  CHECK(apsolve::encoding_for("m.cbor") == apsolve::Encoding::cbor);
  CHECK(apsolve::encoding_for("m.CBOR") == apsolve::Encoding::cbor);
  CHECK(apsolve::encoding_for("m.msgpack") == apsolve::Encoding::msgpack);
  CHECK(apsolve::encoding_for("m.mpk") == apsolve::Encoding::msgpack);
  CHECK(apsolve::encoding_for("cbor/m.json") == apsolve::Encoding::json);
}

TEST_CASE("format: atomic writes leave the new file and no temporary") {
  TempDir dir;
  const fs::path target = dir.path / "out.json";
  apsolve::write_file_atomic(target, "first");
  CHECK(slurp(target) == "first");
  apsolve::write_file_atomic(target, std::string(1 << 20, 'x'));  // replaces, not appends
  CHECK(slurp(target) == std::string(1 << 20, 'x'));
  apsolve::write_file_atomic(target, "");
  CHECK(slurp(target).empty());
  CHECK(dir.entries() == std::vector<std::string>{"out.json"});
  const auto perms = fs::status(target).permissions();
  CHECK((perms & fs::perms::owner_read) != fs::perms::none);
  CHECK((perms & fs::perms::owner_write) != fs::perms::none);
}

TEST_CASE("format: a failed atomic write leaves nothing behind") {
  TempDir dir;
  const fs::path missing = dir.path / "no-such-dir" / "out.json";
  CHECK_THROWS_WITH_AS(apsolve::write_file_atomic(missing, "data"),
                       doctest::Contains(missing.string().c_str()), std::runtime_error);
  CHECK(dir.entries().empty());
  // The rename fails onto a non-empty directory: the temporary is removed, the directory kept.
  fs::create_directories(dir.path / "taken" / "inside");
  CHECK_THROWS_AS(apsolve::write_file_atomic(dir.path / "taken", "data"), std::runtime_error);
  CHECK(dir.entries() == std::vector<std::string>{"taken"});
  CHECK(fs::is_directory(dir.path / "taken" / "inside"));
  // write_model / write_document go through the same path.
  apsolve::Model m = apsolve::model_from_json(json::parse(R"({"format": "fa-mdp/1", "discount": 0,
      "states": 1, "factors": [{"values": 1}], "transitions": [{"state": 0, "action": "*",
      "next": {"0": 1}}]})"), "one.json");
  CHECK_THROWS_AS(apsolve::write_model(m, missing), std::runtime_error);
  CHECK(dir.entries() == std::vector<std::string>{"taken"});
}

TEST_CASE("format: read_document errors name the file") {
  TempDir dir;
  const fs::path missing = dir.path / "absent.json";
  try {
    apsolve::read_document(missing);
    FAIL("no error");
  } catch (const apsolve::InputError& e) {
    CHECK(e.file() == missing.string());
    CHECK(std::string(e.what()).find("cannot open the file") != std::string::npos);
  }
  CHECK_THROWS_WITH_AS(apsolve::read_document(dir.path), doctest::Contains("is a directory"),
                       apsolve::InputError);
  std::ofstream(dir.path / "empty.json").close();
  CHECK_THROWS_AS(apsolve::read_document(dir.path / "empty.json"), apsolve::InputError);
  std::ofstream(dir.path / "trailing.json") << "{\"a\": 1} x";
  CHECK_THROWS_WITH_AS(apsolve::read_document(dir.path / "trailing.json"),
                       doctest::Contains("syntax error"), apsolve::InputError);
  std::ofstream(dir.path / "dup.cbor", std::ios::binary) << std::string("\xa2\x61k\x01\x61k\x02", 7);
  try {
    apsolve::read_document(dir.path / "dup.cbor");
    FAIL("no error");
  } catch (const apsolve::InputError& e) {
    CHECK(e.pointer() == "/k");
    CHECK(std::string(e.what()).find("duplicate key") != std::string::npos);
  }
  const json doc = {{"a", {1, 2.5, "x", nullptr, true}}, {"b", {{"c", -3}}}};
  apsolve::write_document(doc, dir.path / "doc.json");
  CHECK(apsolve::read_document(dir.path / "doc.json") == doc);
  apsolve::write_document(doc, dir.path / "doc.msgpack");
  CHECK(apsolve::read_document(dir.path / "doc.msgpack") == doc);
}

// JSON's lexer refuses invalid UTF-8 itself; CBOR and MessagePack strings are checked by the
// loader's SAX builder, so the model is refused at the string's pointer before anything runs.
TEST_CASE("format: invalid UTF-8 in CBOR and MessagePack strings is refused at its pointer") {
  TempDir dir;
  json doc = json::parse(slurp(fs::path(APSOLVE_SOURCE_DIR) / "models" / "figure1.json"));
  REQUIRE(doc["states"].size() >= 2);
  const struct {
    std::string bytes, what;
  } bad[] = {{"s\xff", "0xFF"},          // never in UTF-8
             {"s\xc0\xaf", "0xC0"},      // overlong '/'
             {"s\xed\xa0\x80", "0xED"},  // a UTF-16 surrogate
             {"s\xe2\x82", "0xE2"}};     // cut short
  for (const auto& b : bad) {
    for (const char* ending : {".cbor", ".msgpack"}) {
      INFO(b.what, ending);
      json d = doc;
      d["states"][1] = b.bytes;
      std::string bytes;
      if (std::string(ending) == ".cbor") json::to_cbor(d, nlohmann::detail::output_adapter<char>(bytes));
      else json::to_msgpack(d, nlohmann::detail::output_adapter<char>(bytes));
      const fs::path file = dir.path / (std::string("m") + ending);
      std::ofstream(file, std::ios::binary) << bytes;
      try {
        (void)apsolve::load_model(file);
        FAIL("loaded");
      } catch (const apsolve::InputError& e) {
        CHECK(e.pointer() == "/states/1");
        CHECK(e.problem().find("not valid UTF-8 (byte " + b.what) != std::string::npos);
      }
      CHECK_THROWS_WITH_AS(apsolve::parse_document(bytes, apsolve::encoding_for(file), "m"),
                           doctest::Contains("not valid UTF-8"), apsolve::InputError);
    }
  }
  // Valid multi-byte text (2, 3 and 4 bytes) loads.
  json d = doc;
  d["description"] = "\xc3\xa9\xe2\x82\xac\xf0\x9f\x98\x80";
  std::string bytes;
  json::to_cbor(d, nlohmann::detail::output_adapter<char>(bytes));
  std::ofstream(dir.path / "ok.cbor", std::ios::binary) << bytes;
  CHECK(apsolve::load_model(dir.path / "ok.cbor").description == "\xc3\xa9\xe2\x82\xac\xf0\x9f\x98\x80");
}
