// The engine's JSON Schema validator (engine/experiment/JsonSchema.hpp) against the official
// JSON-Schema-Test-Suite (Debian's json-schema-test-suite, draft 7: the newest draft it ships;
// the keywords our schemas use mean the same there as in 2020-12). Every test group of the
// keywords the validator implements whose schema uses only those keywords is run; a group that
// needs another keyword ($ref, pattern, tuple items, ...) tests something the validator does
// not claim, and is left out.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "engine/experiment/JsonSchema.hpp"

using json = nlohmann::json;
using poreflow::engine::experiment::schemaViolations;
namespace fs = std::filesystem;

namespace {

const fs::path kSuite = "/usr/share/json-schema-test-suite/tests/draft7";

const std::set<std::string> kKeywords = {"type",
                                         "properties",
                                         "required",
                                         "additionalProperties",
                                         "items",
                                         "minItems",
                                         "maxItems",
                                         "minLength",
                                         "maxLength",
                                         "enum",
                                         "const",
                                         "minimum",
                                         "maximum",
                                         "exclusiveMinimum",
                                         "exclusiveMaximum",
                                         "oneOf",
                                         "anyOf",
                                         "default",
                                         "description",
                                         "title"};

/// Whether every keyword of `schema`, at every depth, is one the validator implements (and
/// "items" is a schema, not draft 7's tuple form).
bool onlyImplemented(const json& schema) {
  if (schema.is_boolean()) return false;  // boolean schemas: not used by our schemas
  if (!schema.is_object()) return false;
  for (const auto& [key, v] : schema.items()) {
    if (!kKeywords.contains(key)) return false;
    if (key == "properties") {
      for (const auto& [name, sub] : v.items())
        if (!onlyImplemented(sub)) return false;
    } else if (key == "items" || (key == "additionalProperties" && v.is_object())) {
      if (!onlyImplemented(v)) return false;
    } else if (key == "additionalProperties" && v != false) {
      return false;  // true is the default; only false and schemas are claimed
    } else if (key == "oneOf" || key == "anyOf") {
      for (const auto& sub : v)
        if (!onlyImplemented(sub)) return false;
    }
  }
  return true;
}

}  // namespace

TEST(JsonSchemaSuite, TheImplementedKeywordsPassTheOfficialTests) {
  if (!fs::exists(kSuite)) GTEST_SKIP() << kSuite << " missing: apt-get install json-schema-test-suite";
  int run = 0, groups = 0;
  for (const char* file : {"type", "properties", "required", "additionalProperties", "items", "minItems", "maxItems",
                           "minLength", "maxLength", "enum", "const", "minimum", "maximum", "exclusiveMinimum",
                           "exclusiveMaximum", "oneOf", "anyOf", "default"}) {
    std::ifstream in(kSuite / (std::string(file) + ".json"));
    ASSERT_TRUE(in) << file;
    for (const json& group : json::parse(in)) {
      if (!onlyImplemented(group["schema"])) continue;
      ++groups;
      for (const json& t : group["tests"]) {
        const bool valid = schemaViolations(group["schema"], t["data"]).empty();
        EXPECT_EQ(valid, t["valid"].get<bool>())
            << file << ": " << group["description"] << " / " << t["description"] << ": " << t["data"].dump();
        ++run;
      }
    }
  }
  std::printf("JSON-Schema-Test-Suite draft 7: %d tests in %d groups\n", run, groups);
  EXPECT_GT(run, 100);
}
