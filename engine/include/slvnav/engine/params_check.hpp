// slvnav engine: checks a node's `params:` map against the plugin's declared ParamSpec list and converts the
// values to SI (the YAML key carries the unit: name + "_" + unit).
#pragma once

#include <slvnav/engine/config_tree.hpp>
#include <slvnav/params.hpp>

#include <string>
#include <vector>

namespace slvnav::engine {

/// Factor that converts a value given in `unit` (a YAML key suffix, e.g. "deg_h") to SI; false if unknown.
bool unit_to_si(const std::string& unit, double& factor);

/// The YAML key of a parameter: name + "_" + unit, or the bare name without a unit.
std::string param_key(const ParamSpec& spec);

/// Whether `value` (in the spec's YAML unit) lies within its declared bounds, inclusive or exclusive per the flags.
bool within_bounds(const ParamSpec& spec, double value);

/// The declared bounds as text, e.g. "0 < rate_hz <= 1000" with `what` = "rate_hz"; "" when unbounded.
std::string bounds_text(const ParamSpec& spec, const std::string& what);

/// One line describing a parameter for `slvnav plugins`: key, type, default, bounds, rule, doc.
std::string describe_param(const ParamSpec& spec);

/// Validates `params` (a map, or null for none) against `specs` for plugin type `type_name`; every problem goes
/// into `diag` with its mark. Relative paths are resolved against the folder of the file they are written in
/// (falling back to `config_dir`). Returns the SI values (with defaults).
Params check_params(const ConfigNode* params, const Mark& owner_mark, const std::string& type_name,
                    const ParamSpec* specs, std::size_t spec_count, const std::string& config_dir,
                    Diagnostics& diag);

/// A kPath value as check_params reads it: relative to the folder of the file it is written in (falling back to
/// `config_dir`), lexically normalised. Not checked for existence.
std::string resolved_path(const ConfigNode& value, const std::string& config_dir);

/// Caller: `slvnav config` (effective_config.hpp). `params` (a map, or null) with every declared parameter that has
/// a value, in declaration order: the entries as written (file:line:col kept; paths resolved as by
/// resolved_path), and for each absent parameter with a non-empty default the default's YAML text as a node whose
/// marks name no file (the origin "default"); entries that match no declaration follow as they are. The values are
/// the ones check_params takes.
ConfigNode with_defaults(const ConfigNode* params, const ParamSpec* specs, std::size_t spec_count,
                         const std::string& config_dir);

}  // namespace slvnav::engine
