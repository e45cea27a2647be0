#include "engine/io/JsonInput.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

#include "engine/core/Error.hpp"

namespace poreflow::engine {

using json = nlohmann::json;

namespace {
/// The first number of `text` (outside strings) that is not zero but reads as zero: nlohmann
/// would store 1e-400 as 0 without a word.
std::string firstUnderflow(std::string_view text) {
  bool in_string = false;
  for (std::size_t k = 0; k < text.size(); ++k) {
    const char c = text[k];
    if (in_string) {
      if (c == '\\') ++k;
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    if (c != '-' && (c < '0' || c > '9')) continue;
    std::size_t end = k;
    while (end < text.size() && std::string_view("0123456789+-.eE").find(text[end]) != std::string_view::npos) ++end;
    const std::string token(text.substr(k, end - k));
    const auto exponent = token.find_first_of("eE");
    const bool nonzero = token.substr(0, exponent).find_first_of("123456789") != std::string::npos;
    if (nonzero && std::strtod(token.c_str(), nullptr) == 0.0) return token;
    k = end - 1;
  }
  return "";
}
}  // namespace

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
        if (!keys.empty() && !keys.back().insert(parsed.get<std::string>()).second)  // dumped: a NUL stays visible
          problem =
              "the key " + parsed.dump(-1, ' ', false, json::error_handler_t::replace) + " appears twice in one object";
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
  if (const std::string tiny = firstUnderflow(text); !tiny.empty())
    throw InputError(source + ": the number " + tiny.substr(0, 40) + " is too small for a double (it would read as 0)");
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
