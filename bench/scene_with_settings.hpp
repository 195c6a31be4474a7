#pragma once
// A scene file with `--set path=value` assignments applied, for the benchmarks.

#include <stdexcept>
#include <string>
#include <vector>

#include "powderdem/scene/scene.hpp"

namespace powderdem::bench {

inline void apply_settings(v1::Scene& description, const std::vector<std::string>& assignments) {
  for (const std::string& assignment : assignments) {
    const auto equals = assignment.find('=');
    if (equals == std::string::npos)
      throw std::invalid_argument("--set takes path=value, got '" + assignment + "'");
    scene::set_scene_field_text(description, assignment.substr(0, equals),
                                assignment.substr(equals + 1));
  }
}

inline v1::Scene load_scene_with(const std::string& path,
                                 const std::vector<std::string>& assignments) {
  v1::Scene description = scene::load_scene_file(path);
  apply_settings(description, assignments);
  return description;
}

}  // namespace powderdem::bench
