#include "powderdem/scene/shapes.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "powderdem/errors.hpp"
#include "scene_internal.hpp"

namespace powderdem::scene {

using internal::indexed;
using internal::join;

namespace {

constexpr std::uintmax_t kMaxShapeFileBytes = 16u << 20;

Vector3 from_proto(const v1::Vector3& v) { return {v.x(), v.y(), v.z()}; }

v1::Vector3 to_proto(const Vector3& v) {
  v1::Vector3 out;
  out.set_x(v.x());
  out.set_y(v.y());
  out.set_z(v.z());
  return out;
}

double positive_finite(double value, const std::string& path) {
  if (!(value > 0.0) || !std::isfinite(value))
    throw ConfigError(
        path, "must be a positive, finite number (got " + internal::format_number(value) + ")");
  return value;
}

}  // namespace

v1::ClumpShape to_proto(const ClumpShape& shape) {
  v1::ClumpShape out;
  out.set_name(shape.name);
  for (std::size_t u = 0; u < shape.sphere_count(); ++u) {
    v1::ClumpSphere* sphere = out.add_spheres();
    *sphere->mutable_offset() = to_proto(shape.sphere_offset[u]);
    sphere->set_radius(shape.sphere_radius[u]);
  }
  out.set_volume(shape.volume);
  out.set_surface_area(shape.surface_area);
  *out.mutable_principal_inertia_per_density() = to_proto(shape.principal_inertia_per_density);
  return out;
}

ClumpShape from_proto(const v1::ClumpShape& in, const std::string& path) {
  if (in.spheres().empty() || in.spheres_size() > kMaxSpheresPerShape) {
    throw ConfigError(join(path, "spheres"),
                      "a shape needs 1 to " + std::to_string(kMaxSpheresPerShape) +
                          " spheres (got " + std::to_string(in.spheres_size()) + ")");
  }
  ClumpShape shape;
  shape.name = in.name();
  shape.bounding_radius = 0.0;
  for (int u = 0; u < in.spheres_size(); ++u) {
    const std::string sphere_path = join(path, indexed("spheres", u));
    const double radius = positive_finite(in.spheres(u).radius(), join(sphere_path, "radius"));
    const Vector3 offset = from_proto(in.spheres(u).offset());
    // At an equivalent diameter of 1 no sphere can be larger than about the body, nor far from
    // its centre of mass; nor smaller than a thousandth of it, which would set the time step
    // (the generator's smallest sphere is one voxel, at most 256 to a side: 0.004).
    if (!(radius >= kMinShapeSphereRadius && radius <= 1.0)) {
      char text[160];
      std::snprintf(text, sizeof text,
                    "must be in [%g, 1] (lengths are in units of the equivalent diameter), got %g",
                    kMinShapeSphereRadius, radius);
      throw ConfigError(join(sphere_path, "radius"), text);
    }
    if (!offset.allFinite() || offset.norm() > 2.0)
      throw ConfigError(join(sphere_path, "offset"),
                        "must be finite and within 2 equivalent diameters of the centre of mass");
    shape.sphere_offset.push_back(offset);
    shape.sphere_radius.push_back(radius);
    shape.bounding_radius = std::max(shape.bounding_radius, offset.norm() + radius);
  }
  shape.volume = positive_finite(in.volume(), join(path, "volume"));
  if (std::abs(shape.volume / (units::pi / 6.0) - 1.0) > 1e-3) {
    throw ConfigError(join(path, "volume"),
                      "must be pi/6 = 0.5236 (shapes are scaled to an equivalent diameter of 1)");
  }
  shape.surface_area = positive_finite(in.surface_area(), join(path, "surface_area"));
  const std::string inertia_path = join(path, "principal_inertia_per_density");
  const v1::Vector3& inertia = in.principal_inertia_per_density();
  shape.principal_inertia_per_density = {positive_finite(inertia.x(), join(inertia_path, "x")),
                                         positive_finite(inertia.y(), join(inertia_path, "y")),
                                         positive_finite(inertia.z(), join(inertia_path, "z"))};
  return shape;
}

std::string shape_to_json(const v1::ClumpShape& shape) { return internal::message_to_json(shape); }

v1::ClumpShape parse_shape_json(std::string_view json) {
  v1::ClumpShape shape;
  internal::parse_json_into(json, shape, "");
  return shape;
}

v1::ClumpShape load_shape_file(const std::filesystem::path& path) {
  v1::ClumpShape shape;
  internal::parse_json_file_into(path, shape, kMaxShapeFileBytes);
  return shape;
}

std::filesystem::path bundled_shape_dir() {
  if (const char* dir = std::getenv("POWDERDEM_SHAPE_DIR"); dir && *dir) return dir;
  return POWDERDEM_SOURCE_SHAPE_DIR;
}

std::vector<ClumpShape> load_bundled_shapes(std::string_view library, const std::string& path,
                                            const std::filesystem::path& dir) {
  if (library.empty() || library.find('/') != std::string_view::npos ||
      library.find('\\') != std::string_view::npos || library.find("..") != std::string_view::npos)
    throw ConfigError(path,
                      "'" + std::string(library) + "' is not a shape library name (no paths)");
  std::error_code error;
  const std::filesystem::path folder = dir / std::string(library);
  if (!std::filesystem::is_directory(folder, error)) {
    std::vector<std::string> available;
    for (const auto& entry : std::filesystem::directory_iterator(dir, error)) {
      if (entry.is_directory()) available.push_back(entry.path().filename().string());
    }
    std::sort(available.begin(), available.end());
    std::string list;
    for (const std::string& a : available) list += (list.empty() ? "" : ", ") + a;
    throw ConfigError(path, "no bundled shape library named '" + std::string(library) + "' in " +
                                dir.string() + "; available: " + (list.empty() ? "none" : list));
  }
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(folder, error)) {
    if (entry.path().extension() == ".json") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty() || files.size() > static_cast<std::size_t>(kMaxShapesPerLibrary))
    throw ConfigError(path, "the library " + folder.string() + " must hold 1 to " +
                                std::to_string(kMaxShapesPerLibrary) + " shape files");
  std::vector<ClumpShape> shapes;
  for (const auto& file : files) {
    shapes.push_back(from_proto(load_shape_file(file), join(path, file.filename().string())));
  }
  return shapes;
}

}  // namespace powderdem::scene
