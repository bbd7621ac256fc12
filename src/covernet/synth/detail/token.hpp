#pragma once
// Deterministic nuScenes-style tokens: 32 lowercase hex characters that depend only on
// (seed, table, index). Within one (seed, table) distinct indices give distinct tokens
// (the first 64 bits are a bijection of the index), so no collision check is needed.

#include <cstdint>
#include <string>
#include <string_view>

namespace covernet::synth {

// `table` names the token space ("sample_annotation", "map:lane", ...).
std::string make_token(std::uint64_t seed, std::string_view table, std::uint64_t index);

}  // namespace covernet::synth
