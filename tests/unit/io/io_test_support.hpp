#pragma once
// Scenes and an independent HDF5 reader for the io tests. The reader uses the C API directly,
// not powderdem_io's own helpers, so the tests check the files rather than agree with themselves.

#include <hdf5.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "powderdem/config.hpp"

namespace powderdem::io::testing {

// Bit-for-bit equality of `count` values, where == would call -0.0 and 0.0 equal and NaN unequal.
template <class T>
bool same_bits(const T* a, const T* b, std::size_t count) {
  return count == 0 || std::memcmp(a, b, count * sizeof(T)) == 0;
}

// A fresh directory, removed with everything in it when the test ends.
class ScratchDir {
 public:
  ScratchDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "powderdem-io-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~ScratchDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline Population test_population() {
  Population p;
  p.name = "pa12";
  p.diameter_min_m = 28e-6;
  p.diameter_max_m = 32e-6;
  return p;
}

inline ExplicitParticle particle(Vector3 position_m, Vector3 velocity_m_per_s = Vector3::Zero(),
                                 double radius_m = 15e-6) {
  ExplicitParticle p;
  p.position_m = position_m;
  p.velocity_m_per_s = velocity_m_per_s;
  p.radius_m = radius_m;
  return p;
}

// Spheres on a substrate, one sliding, one spinning, one resting on two others: sphere-sphere and
// sphere-wall contacts with loaded Mindlin springs, so a restart that lost contact history would
// take a different path.
inline SimulationConfig resting_spheres() {
  SimulationConfig config;
  config.domain.lower_m = Vector3(0.0, 0.0, 0.0);
  config.domain.upper_m = Vector3(300e-6, 200e-6, 300e-6);
  PlaneWall substrate;
  substrate.name = "substrate";
  substrate.temperature_k = 393.0;
  config.planes.push_back(substrate);
  config.populations.push_back(test_population());
  ExplicitInsertion insertion;
  // Overlaps of a nanometre: near the adhesive equilibrium, so the spheres stay in contact.
  const double z = 15e-6 - 1e-9;
  insertion.particles.push_back(particle({100e-6, 100e-6, z}, {2e-3, 0.0, 0.0}));
  insertion.particles.push_back(particle({130e-6 - 2e-9, 100e-6, z}));
  insertion.particles.push_back(particle({115e-6, 100e-6, z + 24.8e-6}, {0.0, 1e-3, 0.0}, 14e-6));
  ExplicitParticle spinning = particle({200e-6, 60e-6, z});
  spinning.angular_velocity_rad_per_s = Vector3(0.0, 300.0, 50.0);
  insertion.particles.push_back(spinning);
  config.insertions.push_back(insertion);
  config.end_time_s = 1e-3;
  return config;
}

// Spheres far from each other and from every wall, without gravity: nothing happens but time,
// which is all the output schedule needs. With `blade`, a blade far from them settles until
// 0.2 ms, spreads until 0.5 ms and then rests.
inline SimulationConfig drifting_spheres(double dt_s, bool blade = false) {
  SimulationConfig config;
  config.domain.lower_m = Vector3(0.0, 0.0, 0.0);
  config.domain.upper_m = Vector3(500e-6, 200e-6, 300e-6);
  config.populations.push_back(test_population());
  ExplicitInsertion insertion;
  insertion.particles.push_back(particle({250e-6, 50e-6, 150e-6}, {1e-3, 0.0, 0.0}));
  insertion.particles.push_back(particle({400e-6, 150e-6, 150e-6}, {0.0, 0.0, -1e-3}));
  config.insertions.push_back(insertion);
  config.gravity_m_per_s2 = Vector3::Zero();
  config.time_step.fixed_dt_s = dt_s;
  config.end_time_s = 1e-3;
  if (blade) {
    Blade b;
    b.start_x_m = 0.0;
    b.start_time_s = 2e-4;
    b.speed_m_per_s = 0.05;
    b.stop_x_m = 15e-6;
    b.thickness_m = 20e-6;
    config.blade = b;
  }
  return config;
}

// ------------------------------------------------------------------ reading HDF5 files

class H5Object {
 public:
  H5Object(hid_t id, herr_t (*closer)(hid_t)) : id_(id), close_(closer) {
    if (id_ < 0) throw std::runtime_error("HDF5 call failed");
  }
  ~H5Object() {
    if (id_ >= 0) close_(id_);
  }
  H5Object(H5Object&& other) noexcept : id_(other.id_), close_(other.close_) { other.id_ = -1; }
  H5Object& operator=(H5Object&&) = delete;
  hid_t get() const { return id_; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

inline H5Object open_read_only(const std::filesystem::path& path) {
  return H5Object(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
}

inline bool exists(hid_t file, const std::string& path) {
  // H5Lexists wants every intermediate group to exist, so walk the path one link at a time.
  std::string prefix;
  std::size_t start = 1;
  while (start <= path.size()) {
    const std::size_t end = std::min(path.find('/', start), path.size());
    prefix += '/';
    prefix.append(path, start, end - start);
    if (H5Lexists(file, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    start = end + 1;
  }
  return true;
}

inline std::vector<hsize_t> shape(hid_t file, const std::string& path) {
  const H5Object dataset(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose);
  const H5Object space(H5Dget_space(dataset.get()), H5Sclose);
  std::vector<hsize_t> dims(static_cast<std::size_t>(H5Sget_simple_extent_ndims(space.get())));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims;
}

template <class T>
std::vector<T> read(hid_t file, const std::string& path) {
  const H5Object dataset(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose);
  const H5Object space(H5Dget_space(dataset.get()), H5Sclose);
  std::vector<T> values(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.get())));
  hid_t type = H5T_NATIVE_DOUBLE;
  if constexpr (std::is_same_v<T, std::int32_t>) type = H5T_NATIVE_INT32;
  if constexpr (std::is_same_v<T, std::int64_t>) type = H5T_NATIVE_INT64;
  if (!values.empty() &&
      H5Dread(dataset.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0) {
    throw std::runtime_error("reading " + path);
  }
  return values;
}

inline H5Object string_type() {
  H5Object type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  return type;
}

inline std::vector<std::string> read_strings(hid_t file, const std::string& path) {
  const H5Object dataset(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose);
  const H5Object space(H5Dget_space(dataset.get()), H5Sclose);
  const H5Object type = string_type();
  std::vector<char*> pointers(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.get())));
  if (!pointers.empty()) {
    H5Dread(dataset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, pointers.data());
  }
  std::vector<std::string> values(pointers.begin(), pointers.end());
  for (char* p : pointers) H5free_memory(p);
  return values;
}

// An attribute of the object at `path`: nullopt when absent.
inline std::optional<std::string> string_attribute(hid_t file, const std::string& path,
                                                   const char* name) {
  if (H5Aexists_by_name(file, path.c_str(), name, H5P_DEFAULT) <= 0) return std::nullopt;
  const H5Object attribute(H5Aopen_by_name(file, path.c_str(), name, H5P_DEFAULT, H5P_DEFAULT),
                           H5Aclose);
  const H5Object type = string_type();
  char* pointer = nullptr;
  if (H5Aread(attribute.get(), type.get(), &pointer) < 0) return std::nullopt;
  std::string value = pointer;
  H5free_memory(pointer);
  return value;
}

template <class T>
T scalar_attribute(hid_t file, const std::string& path, const char* name) {
  const H5Object attribute(H5Aopen_by_name(file, path.c_str(), name, H5P_DEFAULT, H5P_DEFAULT),
                           H5Aclose);
  T value{};
  const hid_t type = std::is_same_v<T, double> ? H5T_NATIVE_DOUBLE : H5T_NATIVE_INT64;
  if (H5Aread(attribute.get(), type, &value) < 0) throw std::runtime_error("reading " + path);
  return value;
}

}  // namespace powderdem::io::testing
