#pragma once
// Closed triangle meshes as shape targets: reading STL (ASCII and binary) and Wavefront OBJ,
// writing binary or ASCII STL, and the checks a target needs (closed, consistently oriented).

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "powderdem/units.hpp"

namespace powderdem {

// Bounds on what a mesh file may hold, so that a malformed or hostile file cannot exhaust memory.
inline constexpr std::int64_t kMaxMeshFileBytes = 256ll << 20;
inline constexpr std::int64_t kMaxMeshTriangles = 4'000'000;

// A triangle soup: three corners per triangle, counter-clockwise seen from outside for a
// consistently oriented surface. Units are whatever the file used: shapes are scaled to an
// equivalent diameter of 1 afterwards, so only proportions matter.
struct TriangleMesh {
  std::vector<std::array<Vector3, 3>> triangles;
};

// STL (ASCII or binary, told apart by the binary layout's exact file size) or OBJ (by the
// extension .obj; polygons are split into fans). Errors name the file and, for text, the line.
TriangleMesh read_mesh_file(const std::filesystem::path& path);

enum class StlEncoding { binary, ascii };
void write_stl(const std::filesystem::path& path, const TriangleMesh& mesh, StlEncoding encoding);

// The enclosed volume by the divergence theorem: positive for outward-facing triangles.
double signed_volume_m3(const TriangleMesh& mesh);

// Throws std::invalid_argument unless, once corners at identical coordinates are merged and
// triangles with a repeated corner dropped, every edge is shared by exactly two triangles that
// run along it in opposite directions: a closed, consistently oriented surface. `what` names the
// mesh in the message.
void check_closed_and_oriented(const TriangleMesh& mesh, const std::string& what);

}  // namespace powderdem
