#include "engine/io/JsonInput.hpp"

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

#include "engine/core/Error.hpp"

namespace poreflow::engine {

using json = nlohmann::json;

json parseJsonStrict(std::string_view text, const std::string& source) {
  std::vector<std::set<std::string>> keys;  // one set per object open now
  std::string problem;
  const json::parser_callback_t check = [&](int depth, json::parse_event_t event, json& parsed) {
    if (!problem.empty()) return false;
    switch (event) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start:
        if (depth >= kMaxJsonDepth) problem = "nested deeper than " + std::to_string(kMaxJsonDepth) + " levels";
        if (event == json::parse_event_t::object_start) keys.emplace_back();
        break;
      case json::parse_event_t::object_end:
        if (!keys.empty()) keys.pop_back();
        break;
      case json::parse_event_t::key:
        if (!keys.empty() && !keys.back().insert(parsed.get<std::string>()).second)
          problem = "the key \"" + parsed.get<std::string>() + "\" appears twice in one object";
        break;
      default:
        break;
    }
    return problem.empty();
  };
  json j;
  try {
    j = json::parse(text.begin(), text.end(), check);
  } catch (const json::parse_error& e) {
    if (!problem.empty()) throw InputError(source + ": " + problem);
    throw InputError(source + ": malformed JSON at byte " + std::to_string(e.byte) + ": " + e.what());
  } catch (const json::exception& e) {
    // An overflowing number ("number overflow parsing '1e400'") is out_of_range, not parse_error.
    throw InputError(source + ": malformed JSON: " + e.what());
  }
  if (!problem.empty()) throw InputError(source + ": " + problem);
  return j;
}

json readJsonFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path + ": is a directory, not a JSON file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read " + path);
  std::ostringstream s;
  s << in.rdbuf();
  return parseJsonStrict(s.str(), path);
}

}  // namespace poreflow::engine
