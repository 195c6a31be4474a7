// The scenes shipped in the source tree's scenes/ directory, found by name.

#include <algorithm>
#include <cstdlib>

#include "powderdem/scene/scene.hpp"

namespace powderdem::scene {

std::filesystem::path bundled_scene_dir() {
  if (const char* dir = std::getenv("POWDERDEM_SCENE_DIR"); dir && *dir) return dir;
  return POWDERDEM_SOURCE_SCENE_DIR;
}

std::filesystem::path find_bundled_scene(std::string_view name, const std::filesystem::path& dir) {
  // A name, not a path: a client of the server must not reach files outside the directory.
  if (name.empty() || name.find('/') != std::string_view::npos ||
      name.find('\\') != std::string_view::npos || name.find("..") != std::string_view::npos) {
    throw ConfigError("scene",
                      "'" + std::string(name) + "' is not a bundled scene name (no paths)");
  }
  const std::filesystem::path file = dir / (std::string(name) + ".json");
  std::error_code error;
  if (std::filesystem::is_regular_file(file, error)) return file;
  std::vector<std::string> available;
  for (const auto& entry : std::filesystem::directory_iterator(dir, error)) {
    if (entry.path().extension() == ".json") available.push_back(entry.path().stem().string());
  }
  std::sort(available.begin(), available.end());
  std::string list;
  for (const std::string& a : available) list += (list.empty() ? "" : ", ") + a;
  throw ConfigError("scene", "no bundled scene named '" + std::string(name) + "' in " +
                                 dir.string() + "; available: " + (list.empty() ? "none" : list));
}

}  // namespace powderdem::scene
