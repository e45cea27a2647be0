#pragma once
/// @file JsonSchema.hpp
/// The subset of JSON Schema (draft 2020-12) that poreflow's own schemas use, so that a job spec
/// is checked against schema/job.schema.json itself, the one place its rules and defaults live,
/// and a result document against schema/result.schema.json:
///   type (a name or a list; "integer" is a number with no fraction), properties, required,
///   additionalProperties (false or a schema), items, minItems, maxItems, minLength, maxLength,
///   enum, const,
///   minimum, maximum, exclusiveMinimum, exclusiveMaximum, oneOf, anyOf, default, description.
/// Other keywords ($schema, $id, title, ...) are ignored.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace poreflow::engine::experiment {

/// The first few violations, each "path: what is wrong" (path like "window.t_max_s"); empty
/// when `value` conforms.
std::vector<std::string> schemaViolations(const nlohmann::json& schema, const nlohmann::json& value);

/// `value` with every missing property that has a "default" in `schema` filled in, recursively
/// through nested objects that are present or have defaults themselves.
nlohmann::json withDefaults(const nlohmann::json& schema, const nlohmann::json& value);

}  // namespace poreflow::engine::experiment
