#pragma once
namespace apsolve {
inline constexpr const char* kVersion = "0.1.0";
}
