// The parameter struct as JSON: printed by `cefm segment --print-params`, recorded in
// `--json` output, and edited by `--param stage.name=value` overrides.
#pragma once

#include <cefm/params.h>

#include <string>

namespace cefm {

std::string params_to_json(const Params& params, int indent = 2);
// Applies one "stage.name=value" override; throws std::invalid_argument naming the key on an
// unknown key or a value of the wrong type.
void apply_param_override(Params& params, const std::string& assignment);

}  // namespace cefm
