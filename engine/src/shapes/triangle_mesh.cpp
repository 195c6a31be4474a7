#include "powderdem/triangle_mesh.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string_view>

namespace powderdem {
namespace {

constexpr std::size_t kStlHeaderBytes = 80;
constexpr std::size_t kStlTriangleBytes = 50;  // normal, three corners (12 floats), attribute

std::string read_whole_file(const std::filesystem::path& path) {
  std::error_code error;
  const std::uintmax_t size = std::filesystem::file_size(path, error);
  if (error) throw std::runtime_error(path.string() + ": cannot read: " + error.message());
  if (size > static_cast<std::uintmax_t>(kMaxMeshFileBytes)) {
    throw std::invalid_argument(path.string() + ": " + std::to_string(size) +
                                " bytes, more than the " + std::to_string(kMaxMeshFileBytes) +
                                " a mesh file may have");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot open");
  std::string bytes(size, '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(size));
  if (!in) throw std::runtime_error(path.string() + ": read failed");
  return bytes;
}

std::uint32_t little_endian_u32(const char* p) {
  std::uint32_t value = 0;
  for (int b = 3; b >= 0; --b) value = (value << 8) | static_cast<unsigned char>(p[b]);
  return value;
}

void put_little_endian_u32(std::string& out, std::uint32_t value) {
  for (int b = 0; b < 4; ++b) out.push_back(static_cast<char>((value >> (8 * b)) & 0xff));
}

// Text lines with their numbers, for the error messages of the text formats.
class LineReader {
 public:
  LineReader(const std::string& text, std::string what) : text_(text), what_(std::move(what)) {}

  bool next(std::string_view& line) {
    if (position_ >= text_.size()) return false;
    const std::size_t end = std::min(text_.find('\n', position_), text_.size());
    line = std::string_view(text_).substr(position_, end - position_);
    position_ = end + 1;
    ++number_;
    return true;
  }
  [[noreturn]] void fail(const std::string& reason) const {
    throw std::invalid_argument(what_ + ":" + std::to_string(number_) + ": " + reason);
  }

 private:
  const std::string& text_;
  std::string what_;
  std::size_t position_ = 0;
  int number_ = 0;
};

std::string_view next_word(std::string_view& rest) {
  const std::size_t start = rest.find_first_not_of(" \t\r");
  if (start == std::string_view::npos) {
    rest = {};
    return {};
  }
  rest.remove_prefix(start);
  const std::size_t end = std::min(rest.find_first_of(" \t\r"), rest.size());
  const std::string_view word = rest.substr(0, end);
  rest.remove_prefix(end);
  return word;
}

double parse_coordinate(std::string_view word, const LineReader& lines) {
  double value = 0.0;
  const auto [end, error] = std::from_chars(word.data(), word.data() + word.size(), value);
  if (error != std::errc() || end != word.data() + word.size() || !std::isfinite(value))
    lines.fail("expected a finite number, got '" + std::string(word) + "'");
  return value;
}

Vector3 parse_point(std::string_view& rest, const LineReader& lines) {
  Vector3 p;
  for (int axis = 0; axis < 3; ++axis) p[axis] = parse_coordinate(next_word(rest), lines);
  return p;
}

void check_triangle_count(std::size_t count, const LineReader& lines) {
  if (count > static_cast<std::size_t>(kMaxMeshTriangles))
    lines.fail("more than " + std::to_string(kMaxMeshTriangles) + " triangles");
}

TriangleMesh parse_binary_stl(const std::string& bytes) {
  const std::uint32_t count = little_endian_u32(bytes.data() + kStlHeaderBytes);
  TriangleMesh mesh;
  mesh.triangles.reserve(count);
  const char* record = bytes.data() + kStlHeaderBytes + 4;
  for (std::uint32_t t = 0; t < count; ++t, record += kStlTriangleBytes) {
    std::array<Vector3, 3> corners;
    for (int c = 0; c < 3; ++c) {
      for (int axis = 0; axis < 3; ++axis) {
        // The first three floats are the facet normal, which the winding makes redundant.
        const std::uint32_t word = little_endian_u32(record + 4 * (3 + 3 * c + axis));
        corners[c][axis] = std::bit_cast<float>(word);
      }
    }
    if (!corners[0].allFinite() || !corners[1].allFinite() || !corners[2].allFinite()) {
      throw std::invalid_argument("triangle " + std::to_string(t) +
                                  " has a corner that is not a finite number");
    }
    mesh.triangles.push_back(corners);
  }
  return mesh;
}

TriangleMesh parse_ascii_stl(const std::string& text, const std::string& what) {
  LineReader lines(text, what);
  TriangleMesh mesh;
  std::vector<Vector3> loop;
  bool in_loop = false;
  std::string_view line;
  while (lines.next(line)) {
    std::string_view rest = line;
    const std::string_view keyword = next_word(rest);
    if (keyword == "outer") {
      if (in_loop) lines.fail("'outer loop' inside a loop");
      in_loop = true;
      loop.clear();
    } else if (keyword == "vertex") {
      if (!in_loop) lines.fail("'vertex' outside 'outer loop'");
      if (loop.size() == 3) lines.fail("a facet with more than three vertices");
      loop.push_back(parse_point(rest, lines));
    } else if (keyword == "endloop") {
      if (!in_loop || loop.size() != 3) lines.fail("a facet needs exactly three vertices");
      in_loop = false;
      mesh.triangles.push_back({loop[0], loop[1], loop[2]});
      check_triangle_count(mesh.triangles.size(), lines);
    } else if (!keyword.empty() && keyword != "solid" && keyword != "facet" &&
               keyword != "endfacet" && keyword != "endsolid") {
      lines.fail("unexpected '" + std::string(keyword) + "' in an ASCII STL file");
    }
  }
  if (in_loop) lines.fail("the file ends inside a facet");
  return mesh;
}

// An OBJ vertex reference ("7", "7/2", "7//3", or negative: counted back from the last vertex).
std::size_t parse_obj_index(std::string_view word, std::size_t vertex_count,
                            const LineReader& lines) {
  const std::string_view number = word.substr(0, word.find('/'));
  long long index = 0;
  const auto [end, error] = std::from_chars(number.data(), number.data() + number.size(), index);
  if (error != std::errc() || end != number.data() + number.size() || index == 0)
    lines.fail("bad vertex reference '" + std::string(word) + "'");
  const long long resolved = index > 0 ? index - 1 : static_cast<long long>(vertex_count) + index;
  if (resolved < 0 || resolved >= static_cast<long long>(vertex_count)) {
    lines.fail("vertex reference " + std::to_string(index) + " with " +
               std::to_string(vertex_count) + " vertices defined so far");
  }
  return static_cast<std::size_t>(resolved);
}

TriangleMesh parse_obj(const std::string& text, const std::string& what) {
  LineReader lines(text, what);
  std::vector<Vector3> vertices;
  TriangleMesh mesh;
  std::vector<std::size_t> polygon;
  std::string_view line;
  while (lines.next(line)) {
    std::string_view rest = line;
    const std::string_view keyword = next_word(rest);
    if (keyword == "v") {
      if (vertices.size() >= 3 * static_cast<std::size_t>(kMaxMeshTriangles))
        lines.fail("more than " + std::to_string(3 * kMaxMeshTriangles) + " vertices");
      vertices.push_back(parse_point(rest, lines));
    } else if (keyword == "f") {
      polygon.clear();
      for (std::string_view word = next_word(rest); !word.empty(); word = next_word(rest))
        polygon.push_back(parse_obj_index(word, vertices.size(), lines));
      if (polygon.size() < 3) lines.fail("a face needs at least three vertices");
      for (std::size_t k = 1; k + 1 < polygon.size(); ++k) {
        mesh.triangles.push_back(
            {vertices[polygon[0]], vertices[polygon[k]], vertices[polygon[k + 1]]});
        check_triangle_count(mesh.triangles.size(), lines);
      }
    }
    // Normals, texture coordinates, groups, materials and smoothing carry no geometry.
  }
  return mesh;
}

bool is_binary_stl(const std::string& bytes) {
  if (bytes.size() < kStlHeaderBytes + 4) return false;
  const std::uint64_t count = little_endian_u32(bytes.data() + kStlHeaderBytes);
  return bytes.size() == kStlHeaderBytes + 4 + kStlTriangleBytes * count;
}

bool begins_with_solid(const std::string& bytes) {
  const std::size_t first = bytes.find_first_not_of(" \t\r\n");
  return first != std::string::npos && std::string_view(bytes).substr(first).starts_with("solid");
}

std::string lowercase_extension(const std::filesystem::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension;
}

Vector3 unit_normal(const std::array<Vector3, 3>& t) {
  const Vector3 n = (t[1] - t[0]).cross(t[2] - t[0]);
  const double length = n.norm();
  return length > 0.0 ? Vector3(n / length) : Vector3::Zero();
}

std::string format_point(const Vector3& p) {
  char buffer[96];
  std::snprintf(buffer, sizeof buffer, "(%.9g, %.9g, %.9g)", p.x(), p.y(), p.z());
  return buffer;
}

}  // namespace

TriangleMesh read_mesh_file(const std::filesystem::path& path) {
  const std::string bytes = read_whole_file(path);
  const std::string what = path.string();
  TriangleMesh mesh;
  if (lowercase_extension(path) == ".obj") {
    mesh = parse_obj(bytes, what);
  } else if (is_binary_stl(bytes)) {
    try {
      mesh = parse_binary_stl(bytes);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(what + ": " + e.what());
    }
  } else if (begins_with_solid(bytes)) {
    mesh = parse_ascii_stl(bytes, what);
  } else {
    throw std::invalid_argument(
        what +
        ": not an STL file (its size does not match a binary STL's triangle count, and it does "
        "not begin with 'solid') nor an .obj");
  }
  if (mesh.triangles.empty()) throw std::invalid_argument(what + ": no triangles");
  return mesh;
}

void write_stl(const std::filesystem::path& path, const TriangleMesh& mesh, StlEncoding encoding) {
  if (mesh.triangles.size() > static_cast<std::size_t>(kMaxMeshTriangles)) {
    throw std::invalid_argument("a mesh of " + std::to_string(mesh.triangles.size()) +
                                " triangles, more than the " + std::to_string(kMaxMeshTriangles) +
                                " an STL file may have");
  }
  std::string out;
  if (encoding == StlEncoding::binary) {
    out.assign(kStlHeaderBytes, '\0');
    const std::string_view header = "powderdem binary STL";
    std::copy(header.begin(), header.end(), out.begin());
    put_little_endian_u32(out, static_cast<std::uint32_t>(mesh.triangles.size()));
    for (const auto& t : mesh.triangles) {
      const Vector3 n = unit_normal(t);
      for (int axis = 0; axis < 3; ++axis)
        put_little_endian_u32(out, std::bit_cast<std::uint32_t>(static_cast<float>(n[axis])));
      for (const Vector3& corner : t) {
        for (int axis = 0; axis < 3; ++axis) {
          put_little_endian_u32(out,
                                std::bit_cast<std::uint32_t>(static_cast<float>(corner[axis])));
        }
      }
      out.append(2, '\0');
    }
  } else {
    std::ostringstream text;
    text.precision(9);
    text << "solid powderdem\n";
    for (const auto& t : mesh.triangles) {
      const Vector3 n = unit_normal(t);
      text << "  facet normal " << n.x() << ' ' << n.y() << ' ' << n.z() << "\n    outer loop\n";
      for (const Vector3& corner : t)
        text << "      vertex " << corner.x() << ' ' << corner.y() << ' ' << corner.z() << '\n';
      text << "    endloop\n  endfacet\n";
    }
    text << "endsolid powderdem\n";
    out = text.str();
  }
  std::ofstream file(path, std::ios::binary);
  file.write(out.data(), static_cast<std::streamsize>(out.size()));
  if (!file) throw std::runtime_error(path.string() + ": cannot write");
}

double signed_volume_m3(const TriangleMesh& mesh) {
  if (mesh.triangles.empty()) return 0.0;
  // About a point on the mesh rather than the origin, so that far-off meshes keep their digits.
  const Vector3 origin = mesh.triangles.front()[0];
  double six_volume = 0.0;
  for (const auto& t : mesh.triangles)
    six_volume += (t[0] - origin).dot((t[1] - origin).cross(t[2] - origin));
  return six_volume / 6.0;
}

void check_closed_and_oriented(const TriangleMesh& mesh, const std::string& what) {
  // Merge corners with identical coordinates into numbered vertices.
  std::vector<Vector3> corners;
  corners.reserve(3 * mesh.triangles.size());
  for (const auto& t : mesh.triangles) corners.insert(corners.end(), t.begin(), t.end());
  auto lexicographic = [](const Vector3& a, const Vector3& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  };
  std::vector<Vector3> vertices = corners;
  std::sort(vertices.begin(), vertices.end(), lexicographic);
  vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
  auto vertex_of = [&](const Vector3& p) {
    return static_cast<std::uint32_t>(
        std::lower_bound(vertices.begin(), vertices.end(), p, lexicographic) - vertices.begin());
  };
  using Edge = std::pair<std::uint32_t, std::uint32_t>;  // directed, as the triangle runs
  std::vector<Edge> edges;
  edges.reserve(corners.size());
  for (const auto& t : mesh.triangles) {
    const std::array<std::uint32_t, 3> v{vertex_of(t[0]), vertex_of(t[1]), vertex_of(t[2])};
    if (v[0] == v[1] || v[1] == v[2] || v[2] == v[0]) continue;  // encloses nothing
    for (int c = 0; c < 3; ++c) edges.emplace_back(v[c], v[(c + 1) % 3]);
  }
  if (edges.empty()) throw std::invalid_argument(what + ": no triangle with three corners");
  std::sort(edges.begin(), edges.end());
  const auto repeated = std::adjacent_find(edges.begin(), edges.end());
  if (repeated != edges.end()) {
    throw std::invalid_argument(
        what + ": not a consistently oriented surface: two triangles run the same way along the " +
        "edge from " + format_point(vertices[repeated->first]) + " to " +
        format_point(vertices[repeated->second]) +
        " (flipped triangles, or more than two triangles on an edge)");
  }
  std::int64_t open_edges = 0;
  const Edge* first_open = nullptr;
  for (const Edge& e : edges) {
    if (!std::binary_search(edges.begin(), edges.end(), Edge(e.second, e.first))) {
      if (open_edges++ == 0) first_open = &e;
    }
  }
  if (open_edges > 0) {
    throw std::invalid_argument(what + ": not a closed surface: " + std::to_string(open_edges) +
                                " edges belong to one triangle only, e.g. from " +
                                format_point(vertices[first_open->first]) + " to " +
                                format_point(vertices[first_open->second]));
  }
}

}  // namespace powderdem
