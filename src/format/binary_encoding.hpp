// Internal to src/format: CBOR and MessagePack written piece by piece by the streaming writers
// (models: fa_mdp_writer.cpp; solutions: solution_writer.cpp), each piece as nlohmann's to_cbor
// and to_msgpack write it inside the whole document, so a streamed file has the tree's bytes.
#pragma once
#include <cstdint>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "apsolve/format.hpp"

namespace apsolve::format_detail {

// The head of a map (`map`) or array of n items, in the shortest form (definite lengths).
void container_head(Encoding e, bool map, std::uint64_t n, std::string& out);
// An unsigned integer and a text string, as the tree's number_unsigned and string values.
void encode_unsigned(Encoding e, std::uint64_t v, std::string& out);
void encode_string(Encoding e, std::string_view s, std::string& out);
// Any value, through nlohmann's own encoder (doubles, small trees).
void encode(Encoding e, const nlohmann::json& j, std::string& out);

}  // namespace apsolve::format_detail
