#pragma once
/// @file JsonInput.hpp
/// The one reader of JSON the engine's users hand it (job specs, scenes, exit lists; later
/// request bodies from the network): strict where nlohmann's parser is lenient.
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace poreflow::engine {

/// Deeper nesting than this is refused: no input of ours nests past 5, and a parser (or a
/// destructor) recursing 100,000 deep overflows the stack.
inline constexpr int kMaxJsonDepth = 64;

/// Parses `text`; throws InputError prefixed by `source` for malformed JSON, a number JSON's
/// doubles cannot hold (1e400), nesting deeper than kMaxJsonDepth, and a key repeated within
/// one object (nlohmann would keep the last silently).
nlohmann::json parseJsonStrict(std::string_view text, const std::string& source);

/// Reads a file (or a pipe) and parses it with parseJsonStrict; a missing file or a directory is
/// an InputError naming the path.
nlohmann::json readJsonFile(const std::string& path);

}  // namespace poreflow::engine
