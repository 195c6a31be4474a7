#pragma once
// The field path a scene's resolution refuses, for validation tests.

#include <string>

#include "powderdem/errors.hpp"
#include "powderdem/scene/scene.hpp"

namespace powderdem::test {

// The field path resolve_scene names, or "" when it accepts the scene.
inline std::string rejected_path(const v1::Scene& scene) {
  try {
    scene::resolve_scene(scene);
  } catch (const ConfigError& e) {
    return e.field_path();
  }
  return "";
}

}  // namespace powderdem::test
