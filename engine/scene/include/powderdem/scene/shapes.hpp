#pragma once
// Clump shape files: the Protobuf JSON mapping of v1::ClumpShape (written by `powderdem shapes`),
// their conversion to the engine's ClumpShape with every value checked, and the shape libraries
// shipped in the source tree's shapes/ directory (shapes/<library>/*.json, in file-name order).

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "powderdem/shape.hpp"
#include "powderdem/v1/scene.pb.h"

namespace powderdem::scene {

inline constexpr int kMaxSpheresPerShape = 1000;
inline constexpr double kMinShapeSphereRadius = 1e-3;  // in equivalent diameters
inline constexpr int kMaxShapesPerLibrary = 1000;

// The engine's shape with its mass properties; target and fidelity are left for the caller.
v1::ClumpShape to_proto(const ClumpShape& shape);

// Checks every value (errors name `path` and the field) and derives the bounding radius from the
// spheres.
ClumpShape from_proto(const v1::ClumpShape& shape, const std::string& path);

std::string shape_to_json(const v1::ClumpShape& shape);
v1::ClumpShape parse_shape_json(std::string_view json);
v1::ClumpShape load_shape_file(const std::filesystem::path& path);

// $POWDERDEM_SHAPE_DIR if set, else the source tree's shapes/.
std::filesystem::path bundled_shape_dir();

// Every shape of a bundled library, by name (no paths: a server client must not reach other
// files); errors name `path` and list the libraries there are.
std::vector<ClumpShape> load_bundled_shapes(std::string_view library, const std::string& path,
                                            const std::filesystem::path& dir = bundled_shape_dir());

}  // namespace powderdem::scene
