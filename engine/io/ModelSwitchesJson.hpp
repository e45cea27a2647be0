#pragma once
/// @file ModelSwitchesJson.hpp
/// The `model` object of a scene or a job (contact::ModelSwitches) from and to JSON: one
/// spelling of each switch for both.
#include <nlohmann/json.hpp>
#include <string>

#include "engine/core/contact/ModelSwitches.hpp"

namespace poreflow::engine::io {

/// Reads `model` (an object; missing switches keep the paper's defaults). Throws InputError
/// naming the field (`path`.coulomb_cap: must be "total" or "spring" ...) for an unknown field,
/// a wrong type or an unknown choice.
contact::ModelSwitches modelSwitchesFrom(const nlohmann::json& model, const std::string& path);

/// Every switch, by its JSON name.
nlohmann::json modelSwitchesJson(const contact::ModelSwitches& sw);

}  // namespace poreflow::engine::io
