// The project's JSON Schema validator against valijson (Debian's libvalijson-dev, draft 7) on
// the job schema: time per document and the messages each gives, for a valid spec and a bad one.
// Built when valijson is installed (tests/CMakeLists.txt); docs/service.md has the figures.
#include <chrono>
#include <cstdio>
#include <valijson/adapters/nlohmann_json_adapter.hpp>
#include <valijson/schema.hpp>
#include <valijson/schema_parser.hpp>
#include <valijson/validator.hpp>
#include "engine/experiment/JobSpec.hpp"  // jobSchemaText
#include "engine/experiment/JsonSchema.hpp"
using json = nlohmann::json;
using namespace poreflow::engine::experiment;
int main() {
  const json schema_json = json::parse(jobSchemaText());
  valijson::Schema schema;
  valijson::SchemaParser parser(valijson::SchemaParser::kDraft7);
  valijson::adapters::NlohmannJsonAdapter sa(schema_json);
  parser.populateSchema(sa, schema);
  const json good = json::parse(
      R"({"D_over_dp": 3.5, "Lz_mm": 3, "bed_height_mm": 2, "window": {"t_max_s": 0.1}, "seeds": {"packing": 2}})");
  const json bad = json::parse(R"({"D_over_dp": -1, "Lz_mm": 3, "window": {"t_max_s": "x"}, "thread": 2})");
  for (const json* doc : {&good, &bad}) {
    const int n = 20000;
    auto t0 = std::chrono::steady_clock::now();
    std::size_t ours = 0;
    for (int k = 0; k < n; ++k) ours += schemaViolations(schema_json, *doc).size();
    auto t1 = std::chrono::steady_clock::now();
    std::size_t theirs = 0;
    std::string first;
    for (int k = 0; k < n; ++k) {
      valijson::Validator v;
      valijson::ValidationResults results;
      valijson::adapters::NlohmannJsonAdapter ta(*doc);
      v.validate(schema, ta, &results);
      theirs += results.numErrors();
      if (k == 0 && results.numErrors()) {
        valijson::ValidationResults::Error e;
        results.popError(e);
        first = e.description;
        for (auto& c : e.context) first.append(" @").append(c);
      }
    }
    auto t2 = std::chrono::steady_clock::now();
    std::printf(
        "%s: ours %.2f us/doc (%zu violations/doc), valijson %.2f us/doc (%zu errors/doc); valijson's first: %s\n",
        doc == &good ? "valid spec" : "bad spec", std::chrono::duration<double>(t1 - t0).count() / n * 1e6, ours / n,
        std::chrono::duration<double>(t2 - t1).count() / n * 1e6, theirs / n, first.c_str());
    if (doc == &bad) {
      for (auto& p : schemaViolations(schema_json, *doc)) std::printf("  ours: %s\n", p.c_str());
    }
  }
}
