#pragma once
// The scene layer: scene files (the Protobuf JSON mapping of v1::Scene) in and out, field paths
// for overrides and mid-run changes, and the conversion of a Scene into the engine's
// SimulationConfig with every default applied and every value checked.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "powderdem/config.hpp"
#include "powderdem/errors.hpp"
#include "powderdem/v1/scene.pb.h"

namespace powderdem::scene {

// Strict: unknown fields, values of the wrong type and malformed JSON throw ConfigError whose
// field_path names the offending field (e.g. "blade.speeed_m_per_s"), or "json" for syntax errors.
v1::Scene parse_scene_json(std::string_view json);

// ConfigError("file", ...) when the file cannot be read; otherwise as parse_scene_json.
v1::Scene load_scene_file(const std::filesystem::path& path);

// Pretty JSON with the proto field names; parse_scene_json(scene_to_json(s)) equals s.
std::string scene_to_json(const v1::Scene& scene);

struct ResolvedScene {
  SimulationConfig config;
  OutputSettings output;
  // How derived values were obtained (A_n and the restitution it gives, the models chosen, the
  // time step), one line each, for `powderdem validate`.
  std::vector<std::string> derivations;
  // What was accepted only because ResolveOptions forced it, one line each, for the run's log.
  std::vector<std::string> warnings;
};

struct ResolveOptions {
  // Accept a time step of fewer than kMinStepsPerContact steps per Hertz contact time (the
  // integrator's stable limit, docs/physics.md), with a warning instead of a ConfigError.
  bool force_time_step = false;
};

// Applies the defaults, checks every value against its rule and the bounds of limits.hpp, and
// converts. Throws ConfigError naming the field, e.g. "materials[0].poisson_ratio: must be in
// [0, 0.5), got 0.5".
ResolvedScene resolve_scene(const v1::Scene& scene, const ResolveOptions& options = {});

// Field paths: proto field names joined by '.', repeated entries indexed: "materials[0].name",
// "insertions[1].lattice.spacing_m", "gravity_m_per_s2.z".
using FieldValue = std::variant<double, std::int64_t, bool, std::string>;

// Sets one field. Numbers convert between double and integer fields where no value is lost; enum
// fields take their value name ("ADHESION_MODEL_JKR", or without the prefix: "jkr") or number; a
// string given for a message field is read as JSON. Setting a oneof member selects it. Throws
// ConfigError naming the path on an unknown field, a type mismatch or an index out of range.
void set_scene_field(v1::Scene& scene, std::string_view path, const FieldValue& value);

// For `--set path=value`: parses `text` by the field's type (number, true/false, string, enum
// name; a message field takes a JSON object, a repeated field without an index a JSON array).
void set_scene_field_text(v1::Scene& scene, std::string_view path, std::string_view text);

// The effective value of a scalar field: a field left out reads as the default resolve_scene
// would apply. Enums read as their value name. Throws ConfigError for message or repeated
// fields, for fields of an absent blade/substrate or an unselected oneof, and for fields left
// out that have no default (domain.removal_x_m).
FieldValue get_scene_field(const v1::Scene& scene, std::string_view path);

// Whether a running simulation may take a new value of this field (SetParameter): materials'
// properties, blade motion and temperatures, time step, output, guards, gravity, end time and
// the softening settings. False for geometry, populations, insertions, names and unknown paths.
bool is_runtime_parameter(std::string_view path);

// $POWDERDEM_SCENE_DIR when set, else the source tree's scenes/ directory.
std::filesystem::path bundled_scene_dir();

// "settle" -> <dir>/settle.json (by default the bundled scenes); ConfigError("scene", ...) listing
// the available names when there is none, and for names with a path separator or "..".
std::filesystem::path find_bundled_scene(std::string_view name,
                                         const std::filesystem::path& dir = bundled_scene_dir());

}  // namespace powderdem::scene
