#include "engine/io/JsonInput.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>
#include <vector>

#include "engine/core/Error.hpp"

namespace poreflow::engine {

using json = nlohmann::json;

namespace {

/// Whether a number's text has a non-zero digit before its exponent: one that reads as 0 then
/// was too small for a double (nlohmann would store 1e-400 as 0 without a word).
bool nonZeroMantissa(const std::string& text) {
  return text.substr(0, text.find_first_of("eE")).find_first_of("123456789") != std::string::npos;
}

/// Builds the document from nlohmann's SAX events, the strict checks on the way: depth at each
/// open, a repeated key at each key, an underflowing number at each number (kept until the end,
/// so that malformed text later on is reported first, as it reads). One pass over the text and
/// no callback per value: a DOM parse with a callback, then a second scan for underflows, cost
/// more than the clog statistics of a long run's exits (docs/benchmarks.md).
class StrictDomBuilder {
 public:
  explicit StrictDomBuilder(json& root) : m_root(root) {}

  bool null() { return put(nullptr); }
  bool boolean(bool v) { return put(v); }
  bool number_integer(json::number_integer_t v) { return put(v); }
  bool number_unsigned(json::number_unsigned_t v) { return put(v); }
  bool number_float(json::number_float_t v, const json::string_t& text) {
    if (v == 0 && m_underflow.empty() && nonZeroMantissa(text)) m_underflow = text;
    return put(v);
  }
  bool string(json::string_t& v) { return put(std::move(v)); }
  bool binary(json::binary_t& v) { return put(std::move(v)); }
  bool start_object(std::size_t) { return open(json::object()); }
  bool start_array(std::size_t) { return open(json::array()); }
  bool end_object() { return close(); }
  bool end_array() { return close(); }
  bool key(json::string_t& k) {
    json& object = *m_open.back();
    if (object.contains(k)) {  // dumped: a NUL stays visible
      m_problem =
          "the key " + json(k).dump(-1, ' ', false, json::error_handler_t::replace) + " appears twice in one object";
      return false;
    }
    m_slot = &object[k];
    return true;
  }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception& e) {
    // An overflowing number ("number overflow parsing '1e400'") is out_of_range, not parse_error.
    const auto* syntax = dynamic_cast<const json::parse_error*>(&e);
    m_problem = syntax ? "malformed JSON at byte " + std::to_string(syntax->byte) + ": " + e.what()
                       : std::string("malformed JSON: ") + e.what();
    return false;
  }

  const std::string& problem() const { return m_problem; }
  const std::string& underflow() const { return m_underflow; }

 private:
  /// Places a value: the root, the next element of the open array, or the open object's key.
  json* put(json&& v) {
    if (m_open.empty()) return &(m_root = std::move(v));
    json& parent = *m_open.back();
    if (parent.is_array()) return &parent.emplace_back(std::move(v));
    return &(*m_slot = std::move(v));
  }
  bool open(json&& container) {
    if (m_open.size() >= static_cast<std::size_t>(kMaxJsonDepth)) {
      m_problem = "nested deeper than " + std::to_string(kMaxJsonDepth) + " levels";
      return false;
    }
    m_open.push_back(put(std::move(container)));  // stays valid: its parent grows only once it closes
    return true;
  }
  bool close() {
    m_open.pop_back();
    return true;
  }

  json& m_root;
  std::vector<json*> m_open;  // the arrays and objects open now, outermost first
  json* m_slot = nullptr;     // the open object's value for the last key
  std::string m_problem, m_underflow;
};

}  // namespace

json parseJsonStrict(std::string_view text, const std::string& source) {
  json j;
  StrictDomBuilder builder(j);
  if (!json::sax_parse(text.begin(), text.end(), &builder)) throw InputError(source + ": " + builder.problem());
  if (!builder.underflow().empty())
    throw InputError(source + ": the number " + builder.underflow().substr(0, 40) +
                     " is too small for a double (it would read as 0)");
  return j;
}

json readJsonFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path + ": is a directory, not a JSON file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read " + path);
  // A regular file is read into one buffer of its size: copied through a growing string stream,
  // a list of 10^6 exit times costs more than its parse. Whatever the size said, the read goes on
  // to the end (a pipe has no size; a file may grow or report more than it holds).
  const auto size = std::filesystem::is_regular_file(path, ec) ? std::filesystem::file_size(path, ec) : 0;
  std::string text(ec ? 0 : size, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (in) {
    std::ostringstream rest;
    rest << in.rdbuf();
    text += rest.str();
  }
  return parseJsonStrict(text, path);
}

}  // namespace poreflow::engine
