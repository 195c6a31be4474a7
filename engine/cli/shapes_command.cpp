#include "shapes_command.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <string>

#include "powderdem/errors.hpp"
#include "powderdem/scene/shapes.hpp"
#include "powderdem/shape_generator.hpp"
#include "usage_error.hpp"

namespace powderdem::cli {
namespace {

// The bundled PA12 library: random-ellipsoid-like grains with the aspect ratios of real PA12
// powder (about 1.1 to 2, the PA12 paper in shared/reference), each rough with its own seed, fitted
// with 10 spheres as in that paper. Semi-axes a >= b >= c = 1.
struct LibraryShape {
  Vector3 semi_axes;
  double roughness;
  std::uint64_t seed;
};
constexpr int kLibrarySpheres = 10;
const LibraryShape kPa12Library[] = {
    {{1.12, 1.05, 1.0}, 0.06, 1},  {{1.25, 1.10, 1.0}, 0.08, 2}, {{1.35, 1.30, 1.0}, 0.07, 3},
    {{1.45, 1.15, 1.0}, 0.09, 4},  {{1.55, 1.35, 1.0}, 0.06, 5}, {{1.65, 1.20, 1.0}, 0.10, 6},
    {{1.75, 1.50, 1.0}, 0.08, 7},  {{1.85, 1.30, 1.0}, 0.07, 8}, {{1.95, 1.60, 1.0}, 0.09, 9},
    {{2.00, 1.10, 1.0}, 0.10, 10},
};

struct Request {
  std::string kind;
  std::string mesh_path;
  std::set<std::string> given;  // the options on the command line
  Vector3 axes = Vector3::Ones();
  double roughness = 0.0;
  std::uint64_t seed = 1;
  std::string out;
  std::string name;
  std::string target_stl;
  ClumpGeneratorOptions options;
};

template <typename Number>
Number parse_number(const std::string& text, const std::string& option) {
  Number value{};
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size())
    throw UsageError(option + " takes a number, not '" + text + "'");
  return value;
}

Request parse_request(int count, char** arguments) {
  if (count < 1) throw UsageError("shapes needs ellipsoid, mesh or pa12-library");
  Request r;
  r.kind = arguments[0];
  if (r.kind != "ellipsoid" && r.kind != "mesh" && r.kind != "pa12-library")
    throw UsageError("unknown shapes command '" + r.kind + "'");
  for (int i = 1; i < count; ++i) {
    const std::string arg = arguments[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= count) throw UsageError(arg + " needs a value");
      return arguments[++i];
    };
    if (arg.starts_with("--") && !r.given.insert(arg).second)
      throw UsageError(arg + " given twice");
    if (arg == "--axes") {
      if (i + 3 >= count) throw UsageError("--axes needs three values A B C");
      for (int axis = 0; axis < 3; ++axis) r.axes[axis] = parse_number<double>(value(), arg);
    } else if (arg == "--roughness") {
      r.roughness = parse_number<double>(value(), arg);
    } else if (arg == "--seed") {
      r.seed = parse_number<std::uint64_t>(value(), arg);
    } else if (arg == "--spheres") {
      r.options.max_spheres = parse_number<int>(value(), arg);
    } else if (arg == "--coverage") {
      r.options.coverage_target = parse_number<double>(value(), arg);
    } else if (arg == "--voxels") {
      r.options.voxels_per_axis = parse_number<int>(value(), arg);
    } else if (arg == "--out") {
      r.out = value();
    } else if (arg == "--name") {
      r.name = value();
    } else if (arg == "--target-stl") {
      r.target_stl = value();
    } else if (r.kind == "mesh" && !arg.starts_with("--") && r.mesh_path.empty()) {
      r.mesh_path = arg;
    } else {
      throw UsageError("unexpected argument '" + arg + "'");
    }
  }
  const std::set<std::string> shape_options{"--out",      "--name",   "--spheres",
                                            "--coverage", "--voxels", "--target-stl"};
  std::set<std::string> allowed{"--out", "--target-stl"};
  if (r.kind != "pa12-library") allowed = shape_options;
  if (r.kind == "ellipsoid") allowed.insert({"--axes", "--roughness", "--seed"});
  for (const std::string& option : r.given) {
    if (!allowed.contains(option))
      throw UsageError(option + " does not apply to 'shapes " + r.kind + "'");
  }
  if (r.out.empty()) throw UsageError("shapes " + r.kind + " needs --out");
  if (r.kind == "ellipsoid" && !r.given.contains("--axes"))
    throw UsageError("shapes ellipsoid needs --axes A B C");
  if (r.kind == "mesh" && r.mesh_path.empty())
    throw UsageError("shapes mesh needs a mesh file (.stl or .obj)");
  return r;
}

void write_text_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
}

double equivalent_diameter_m(double volume_m3) { return std::cbrt(6.0 * volume_m3 / units::pi); }

GeneratedClump generate(const ShapeTarget& target, const std::string& name,
                        ClumpGeneratorOptions options) {
  const double diameter_m = equivalent_diameter_m(target.volume_m3());
  const int spheres = options.max_spheres;
  std::fprintf(stderr, "%s: %s\n", name.c_str(), target.description().c_str());
  options.on_sphere = [&](const SpherePlaced& s) {
    std::fprintf(stderr, "  sphere %2d/%d  radius %.4f of the target's d  covers %5.1f%% of it\n",
                 s.index + 1, spheres, s.radius_m / diameter_m, 100.0 * s.covered_fraction);
  };
  return generate_clump(target, name, options);
}

void print_fidelity(const GeneratedClump& clump) {
  const ShapeFidelity& f = clump.fidelity;
  std::printf("shape              %s: %zu spheres\n", clump.shape.name.c_str(),
              clump.shape.sphere_count());
  std::printf("covered            %.1f%% of the target's voxels (voxel %.4f d)\n",
              100.0 * clump.covered_fraction, clump.voxel_m * clump.frame.scale_per_m);
  std::printf("volume ratio       %.4f (clump / target)\n", f.volume_ratio);
  std::printf("surface deviation  mean %.4f d, max %.4f d\n", f.mean_surface_deviation,
              f.max_surface_deviation);
  std::printf("sphericity         %.4f\n", f.sphericity);
  std::printf("elongation         %.4f (b/a), flatness %.4f (c/b)\n", f.elongation, f.flatness);
}

// The shape file, checked by loading it back as a scene would.
void write_shape_file(const GeneratedClump& clump, const std::string& target,
                      const std::filesystem::path& path) {
  v1::ClumpShape proto = scene::to_proto(clump.shape);
  proto.set_target(target);
  v1::ShapeFidelity& f = *proto.mutable_fidelity();
  f.set_volume_ratio(clump.fidelity.volume_ratio);
  f.set_mean_surface_deviation(clump.fidelity.mean_surface_deviation);
  f.set_max_surface_deviation(clump.fidelity.max_surface_deviation);
  f.set_sphericity(clump.fidelity.sphericity);
  f.set_elongation(clump.fidelity.elongation);
  f.set_flatness(clump.fidelity.flatness);
  try {
    scene::from_proto(proto, path.string());
  } catch (const ConfigError& e) {
    throw std::runtime_error(std::string("the shape would not load: ") + e.what());
  }
  write_text_file(path, scene::shape_to_json(proto));
  std::printf("wrote              %s\n", path.string().c_str());
}

// The target's surface in the shape's frame and scale, to draw the two side by side.
void write_target_stl(const ShapeTarget& target, const GeneratedClump& clump,
                      const std::filesystem::path& path) {
  TriangleMesh mesh = target.surface();
  for (auto& t : mesh.triangles) {
    for (Vector3& corner : t) corner = clump.frame.to_principal(corner);
  }
  write_stl(path, mesh, StlEncoding::binary);
  std::printf("wrote              %s\n", path.string().c_str());
}

int single_shape(const Request& r) {
  std::unique_ptr<ShapeTarget> target;
  std::string name = r.name;
  if (r.kind == "ellipsoid") {
    target = std::make_unique<EllipsoidTarget>(r.axes, r.roughness, r.seed);
    if (name.empty()) name = "ellipsoid";
  } else {
    const std::filesystem::path path(r.mesh_path);
    TriangleMesh mesh = read_mesh_file(path);
    const std::string description = "mesh " + path.filename().string() + " (" +
                                    std::to_string(mesh.triangles.size()) + " triangles)";
    target = std::make_unique<MeshTarget>(std::move(mesh), description);
    if (name.empty()) name = path.stem().string();
  }
  const GeneratedClump clump = generate(*target, name, r.options);
  print_fidelity(clump);
  write_shape_file(clump, target->description(), r.out);
  if (!r.target_stl.empty()) write_target_stl(*target, clump, r.target_stl);
  return 0;
}

int pa12_library(const Request& r) {
  const std::filesystem::path dir(r.out);
  std::filesystem::create_directories(dir);
  if (!r.target_stl.empty()) std::filesystem::create_directories(r.target_stl);
  std::string table =
      "| shape | target (semi-axes a:b:c, roughness, seed) | volume ratio | mean dev. (d) | max "
      "dev. (d) | sphericity | elongation b/a | flatness c/b "
      "|\n|---|---|---|---|---|---|---|---|\n";
  int index = 0;
  for (const LibraryShape& entry : kPa12Library) {
    char stem[32];
    char name[32];
    std::snprintf(stem, sizeof stem, "shape-%02d", index);
    std::snprintf(name, sizeof name, "pa12-%02d", index++);
    const EllipsoidTarget target(entry.semi_axes, entry.roughness, entry.seed);
    ClumpGeneratorOptions options;
    options.max_spheres = kLibrarySpheres;
    const GeneratedClump clump = generate(target, name, options);
    print_fidelity(clump);
    write_shape_file(clump, target.description(), dir / (std::string(stem) + ".json"));
    if (!r.target_stl.empty()) {
      write_target_stl(target, clump,
                       std::filesystem::path(r.target_stl) / (std::string(stem) + "-target.stl"));
    }
    const ShapeFidelity& f = clump.fidelity;
    char row[256];
    std::snprintf(
        row, sizeof row, "| %s | %g:%g:%g, %g, %llu | %.3f | %.4f | %.4f | %.3f | %.3f | %.3f |\n",
        stem, entry.semi_axes.x(), entry.semi_axes.y(), entry.semi_axes.z(), entry.roughness,
        static_cast<unsigned long long>(entry.seed), f.volume_ratio, f.mean_surface_deviation,
        f.max_surface_deviation, f.sphericity, f.elongation, f.flatness);
    table += row;
  }
  std::printf("\n%s", table.c_str());
  return 0;
}

}  // namespace

int run_shapes_command(int count, char** arguments) {
  const Request r = parse_request(count, arguments);
  return r.kind == "pa12-library" ? pa12_library(r) : single_shape(r);
}

}  // namespace powderdem::cli
