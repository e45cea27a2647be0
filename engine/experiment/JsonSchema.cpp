#include "engine/experiment/JsonSchema.hpp"

#include <cmath>
#include <sstream>

namespace poreflow::engine::experiment {

namespace {

using json = nlohmann::json;

bool hasType(const json& v, const std::string& type) {
  if (type == "object") return v.is_object();
  if (type == "array") return v.is_array();
  if (type == "string") return v.is_string();
  if (type == "boolean") return v.is_boolean();
  if (type == "null") return v.is_null();
  if (type == "number") return v.is_number();
  if (type == "integer") {
    if (v.is_number_integer()) return true;
    if (!v.is_number_float()) return false;
    const double d = v.get<double>();
    return std::isfinite(d) && d == std::floor(d);
  }
  return false;
}

std::string describe(const json& v) {
  std::string s = v.dump();
  return s.size() > 60 ? s.substr(0, 57) + "..." : s;
}

std::string join(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }

void check(const json& schema, const json& v, const std::string& path, std::vector<std::string>& out) {
  if (out.size() >= 8 || !schema.is_object()) return;
  const std::string where = path.empty() ? "(document)" : path;
  if (auto t = schema.find("type"); t != schema.end()) {
    bool ok = false;
    std::string names;
    if (t->is_string()) {
      ok = hasType(v, *t);
      names = *t;
    } else {
      for (const auto& n : *t) {
        ok = ok || hasType(v, n);
        names += (names.empty() ? "" : " or ") + n.get<std::string>();
      }
    }
    if (!ok) {
      out.push_back(where + ": must be " + names + " (got " + describe(v) + ")");
      return;
    }
  }
  if (auto c = schema.find("const"); c != schema.end() && v != *c)
    out.push_back(where + ": must be " + c->dump() + " (got " + describe(v) + ")");
  if (auto e = schema.find("enum"); e != schema.end()) {
    bool found = false;
    for (const auto& option : *e) found = found || option == v;
    if (!found) out.push_back(where + ": must be one of " + e->dump() + " (got " + describe(v) + ")");
  }
  if (v.is_number()) {
    const double d = v.get<double>();
    if (!std::isfinite(d)) out.push_back(where + ": must be a finite number");
    if (auto m = schema.find("minimum"); m != schema.end() && !(d >= m->get<double>()))
      out.push_back(where + ": must be >= " + m->dump() + " (got " + describe(v) + ")");
    if (auto m = schema.find("maximum"); m != schema.end() && !(d <= m->get<double>()))
      out.push_back(where + ": must be <= " + m->dump() + " (got " + describe(v) + ")");
    if (auto m = schema.find("exclusiveMinimum"); m != schema.end() && !(d > m->get<double>()))
      out.push_back(where + ": must be > " + m->dump() + " (got " + describe(v) + ")");
    if (auto m = schema.find("exclusiveMaximum"); m != schema.end() && !(d < m->get<double>()))
      out.push_back(where + ": must be < " + m->dump() + " (got " + describe(v) + ")");
  }
  if (v.is_string()) {
    // JSON Schema counts characters (code points), not bytes: skip UTF-8 continuation bytes.
    const std::string& text = v.get_ref<const std::string&>();
    std::size_t length = 0;
    for (unsigned char ch : text) length += (ch & 0xC0) != 0x80;
    if (auto m = schema.find("minLength"); m != schema.end() && length < m->get<std::size_t>())
      out.push_back(where + ": needs at least " + m->dump() + " characters (got " + std::to_string(length) + ")");
    if (auto m = schema.find("maxLength"); m != schema.end() && length > m->get<std::size_t>())
      out.push_back(where + ": allows at most " + m->dump() + " characters (got " + std::to_string(length) + ")");
  }
  if (v.is_array()) {
    if (auto m = schema.find("minItems"); m != schema.end() && v.size() < m->get<std::size_t>())
      out.push_back(where + ": needs at least " + m->dump() + " items (got " + std::to_string(v.size()) + ")");
    if (auto m = schema.find("maxItems"); m != schema.end() && v.size() > m->get<std::size_t>())
      out.push_back(where + ": allows at most " + m->dump() + " items (got " + std::to_string(v.size()) + ")");
    if (auto items = schema.find("items"); items != schema.end())
      for (std::size_t k = 0; k < v.size() && out.size() < 8; ++k)
        check(*items, v[k], path + "[" + std::to_string(k) + "]", out);
  }
  if (v.is_object()) {
    if (auto r = schema.find("required"); r != schema.end())
      for (const auto& key : *r)
        if (!v.contains(key.get<std::string>())) out.push_back(join(path, key) + ": is required");
    const auto props = schema.find("properties");
    const auto extra = schema.find("additionalProperties");
    for (const auto& [key, item] : v.items()) {
      if (props != schema.end() && props->contains(key)) {
        check((*props)[key], item, join(path, key), out);
      } else if (extra != schema.end()) {
        if (extra->is_boolean() && !extra->get<bool>()) {
          std::string known;
          if (props != schema.end())
            for (const auto& [name, unused] : props->items()) known += (known.empty() ? "" : ", ") + name;
          out.push_back(join(path, key) + ": unknown field (known: " + known + ")");
        } else if (extra->is_object()) {
          check(*extra, item, join(path, key), out);
        }
      }
    }
  }
  for (const char* combinator : {"oneOf", "anyOf"}) {
    auto alts = schema.find(combinator);
    if (alts == schema.end()) continue;
    int matches = 0;
    std::vector<std::string> first_reasons;
    for (const auto& alt : *alts) {
      std::vector<std::string> reasons;
      check(alt, v, path, reasons);
      if (reasons.empty()) ++matches;
      else if (first_reasons.empty()) first_reasons = reasons;
    }
    const bool one = std::string(combinator) == "oneOf";
    if (matches == 0 || (one && matches > 1)) {
      std::string alternatives;
      for (const auto& alt : *alts)
        alternatives += (alternatives.empty() ? "" : "; ") +
                        (alt.contains("description") ? alt["description"].get<std::string>() : alt.dump());
      out.push_back(where + ": must be one of: " + alternatives + " (got " + describe(v) + ")");
    }
  }
}

}  // namespace

std::vector<std::string> schemaViolations(const json& schema, const json& value) {
  std::vector<std::string> out;
  check(schema, value, "", out);
  return out;
}

json withDefaults(const json& schema, const json& value) {
  json v = value;
  if (!v.is_object() || !schema.is_object()) return v;
  auto props = schema.find("properties");
  if (props == schema.end()) return v;
  for (const auto& [key, sub] : props->items()) {
    if (!v.contains(key)) {
      if (sub.contains("default")) v[key] = sub["default"];
      else if (sub.value("type", json()) == "object" && sub.contains("properties")) v[key] = json::object();
      else continue;
    }
    if (v[key].is_object()) v[key] = withDefaults(sub, v[key]);
  }
  return v;
}

}  // namespace poreflow::engine::experiment
