// Internal to src/format: the binary container's layout (docs/formats.md, "Binary container"),
// shared by its writer and reader, and the header reader it borrows from the fa-mdp/1 reader.
#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "apsolve/format.hpp"
#include "apsolve/model_sink.hpp"

namespace apsolve::format_detail {

inline constexpr char kMagic[8] = {'\x89', 'F', 'A', 'M', 'D', 'P', '\r', '\n'};
inline constexpr std::uint32_t kByteOrderMark = 0x01020304;
// Version 1 has the first seven sections; version 2 adds `available` (state-dependent
// choices: one bit per row, bit r % 64 of word r / 64 set when row r is available). Writers
// write version 1 for a model without a mask, so that older readers still read it.
inline constexpr std::uint32_t kVersion = 2;
inline constexpr std::uint64_t kAlign = 64;
inline constexpr std::uint32_t kSections = 8;  // of the newest version
inline constexpr std::uint32_t sections_of(std::uint32_t version) { return version == 1 ? 7 : 8; }
inline constexpr std::uint32_t version_of(bool masked) { return masked ? 2 : 1; }
inline constexpr std::uint64_t kTableOffset = 32, kEntryBytes = 32;
inline constexpr std::uint64_t header_checksum_offset(std::uint32_t sections) { return kTableOffset + sections * kEntryBytes; }
inline constexpr std::uint64_t header_bytes(std::uint32_t sections) { return header_checksum_offset(sections) + 8; }  // 264, 296
inline constexpr std::uint64_t kHeaderBytes = header_bytes(kSections);

// Section i has id i + 1; they lie in this order, each aligned to kAlign.
struct SectionSpec {
  const char* name;
  std::uint32_t element_bytes;
};
inline constexpr std::array<SectionSpec, kSections> kSectionSpecs{{{"meta", 1},
                                                                   {"group_start", 8},
                                                                   {"row_start", 8},
                                                                   {"column", 4},
                                                                   {"value", 8},
                                                                   {"reward", 8},
                                                                   {"initial", 8},
                                                                   {"available", 8}}};
inline constexpr std::uint32_t kAvailable = 7;  // the mask's section
inline std::uint64_t mask_words(std::uint64_t rows) { return (rows + 63) / 64; }

struct SectionEntry {
  std::uint32_t id = 0, element_bytes = 0;
  std::uint64_t offset = 0, count = 0, checksum = 0;
};

inline std::uint64_t align_up(std::uint64_t x) { return (x + kAlign - 1) / kAlign * kAlign; }

// The fa-mdp/1 reader stopped after format, name, description, discount, states and factors
// (same checks, same messages); `arrays` bytes are counted with the names against the limit.
Model model_header_from_json(const nlohmann::json& doc, const std::string& file,
                             const LoadOptions& options, std::uint64_t arrays);

}  // namespace apsolve::format_detail

namespace apsolve {
// The streaming container writer behind model_writer (binary_writer.cpp).
std::unique_ptr<ModelSink> binary_model_writer(const std::filesystem::path& path,
                                               const OutputOptions& options);
void write_binary_model(const Model& model, const std::filesystem::path& path, const OutputOptions& options = {});
}  // namespace apsolve
