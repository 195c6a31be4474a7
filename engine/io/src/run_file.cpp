#include "powderdem/io/run_file.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <numeric>
#include <variant>

#include "hdf5.hpp"
#include "xdmf.hpp"

namespace powderdem::io {

namespace {

using hdf5::Handle;

constexpr std::int64_t kFormatVersion = 1;

struct SeriesColumn {
  const char* name;
  const char* unit;
  std::variant<double Diagnostics::*, std::int64_t Diagnostics::*> field;
};
const std::array<SeriesColumn, 10> kSeriesColumns{{
    {"time", "s", &Diagnostics::time_s},
    {"step", "1", &Diagnostics::step},
    {"kinetic_energy", "J", &Diagnostics::kinetic_energy_j},
    {"contact_count", "1", &Diagnostics::contact_count},
    {"max_overlap_ratio", "1", &Diagnostics::max_overlap_ratio},
    {"body_count", "1", &Diagnostics::body_count},
    {"removed_past_end", "1", &Diagnostics::removed_past_end},
    {"removed_outside", "1", &Diagnostics::removed_outside},
    {"blade_front_x", "m", &Diagnostics::blade_front_x_m},
    {"mean_temperature", "K", &Diagnostics::mean_temperature_k},
}};

template <class T>
constexpr Number number_of() {
  if constexpr (std::is_same_v<T, double>) return Number::kFloat64;
  if constexpr (std::is_same_v<T, std::int32_t>) return Number::kInt32;
  if constexpr (std::is_same_v<T, std::int64_t>) return Number::kInt64;
}

template <class T>
void write_field(hid_t group, const SnapshotField& field, hsize_t bodies, const T* data) {
  if (number_of<T>() != field.number) {
    throw std::logic_error("snapshot field " + std::string(field.name) + " has the wrong type");
  }
  const std::string name(field.name);
  const Handle dataset =
      field.components == 1
          ? hdf5::write_dataset(group, name, {bodies}, data)
          : hdf5::write_dataset(group, name, {bodies, hsize_t(field.components)}, data);
  hdf5::write_string_attribute(dataset.get(), "unit", field.unit);
}

Handle create_column(hid_t group, const char* name, hid_t file_type, std::string_view unit) {
  Handle dataset = hdf5::create_extendible(group, name, file_type);
  hdf5::write_string_attribute(dataset.get(), "unit", unit);
  return dataset;
}

}  // namespace

struct RunFile::Impl {
  std::filesystem::path path;
  std::filesystem::path xdmf_path;
  Handle file;
  Handle snapshots;
  Handle series_group;
  std::array<Handle, kSeriesColumns.size()> series;
  // <wall>_force_x, _y, _z: the load on each wall, created with the first row (the walls are
  // those of the run, fixed while it lasts).
  std::vector<std::array<Handle, 3>> wall_force;
  Handle string_type;
  Handle event_time;
  Handle event_kind;
  Handle event_text;
  std::vector<XdmfGrid> grids;

  Impl(const std::filesystem::path& h5_path, std::string_view scene_json)
      : path(h5_path), xdmf_path(std::filesystem::path(h5_path).replace_extension(".xdmf")) {
    std::filesystem::remove(xdmf_path);
    file = hdf5::create_file(path);
    hdf5::write_string_attribute(file.get(), "format", "powderdem-run");
    hdf5::write_attribute(file.get(), "format_version", kFormatVersion);
    hdf5::write_string_attribute(file.get(), "scene", scene_json);
    snapshots = hdf5::create_group(file.get(), "snapshots");
    hdf5::create_group(file.get(), "xdmf");

    series_group = hdf5::create_group(file.get(), "series");
    for (std::size_t c = 0; c < kSeriesColumns.size(); ++c) {
      const SeriesColumn& column = kSeriesColumns[c];
      const hid_t type =
          std::visit([]<class T>(T Diagnostics::*) { return hdf5::file_type<T>(); }, column.field);
      series[c] = create_column(series_group.get(), column.name, type, column.unit);
    }

    string_type = hdf5::string_type();
    const Handle events = hdf5::create_group(file.get(), "events");
    event_time = create_column(events.get(), "time", hdf5::file_type<double>(), "s");
    event_kind = create_column(events.get(), "kind", string_type.get(), "");
    event_text = create_column(events.get(), "text", string_type.get(), "");
    flush();
  }

  void write_snapshot(const Simulation& sim) {
    char name[32];
    std::snprintf(name, sizeof name, "%06lld", static_cast<long long>(grids.size()));
    Handle group = hdf5::create_group(snapshots.get(), name);
    hdf5::write_attribute(group.get(), "time", sim.time_s());
    hdf5::write_attribute(group.get(), "step", sim.step_index());
    hdf5::write_string_attribute(group.get(), "phase", phase_name(sim.phase()));

    const BodyArrays& bodies = sim.bodies();
    const SphereArrays& spheres = sim.spheres();
    const auto count = static_cast<hsize_t>(bodies.size());
    const bool clumps = std::any_of(bodies.shape.begin(), bodies.shape.end(),
                                    [](std::int32_t s) { return s >= 0; });
    // Eigen's k x N column-major storage is exactly the N x k row-major layout of the datasets.
    write_field(group.get(), snapshot_field::position, count, bodies.position_m.data());
    write_field(group.get(), snapshot_field::velocity, count, bodies.velocity_m_per_s.data());
    write_field(group.get(), snapshot_field::angular_velocity, count,
                bodies.angular_velocity_rad_per_s.data());
    write_field(group.get(), snapshot_field::radius, count, bodies.equivalent_radius_m.data());
    write_field(group.get(), snapshot_field::temperature, count, bodies.temperature_k.data());
    write_field(group.get(), snapshot_field::population, count, bodies.population.data());
    write_field(group.get(), snapshot_field::id, count, bodies.id.data());
    write_field(group.get(), snapshot_field::orientation, count, bodies.orientation.data());
    write_field(group.get(), snapshot_field::shape, count, bodies.shape.data());
    const auto sphere_count = clumps ? static_cast<hsize_t>(spheres.size()) : hsize_t{0};
    if (clumps) {
      const Handle sphere_group = hdf5::create_group(group.get(), "spheres");
      std::vector<std::int64_t> body_id(sphere_count);
      for (hsize_t s = 0; s < sphere_count; ++s) body_id[s] = bodies.id[spheres.owner[s]];
      write_field(sphere_group.get(), sphere_field::position, sphere_count,
                  spheres.position_m.data());
      write_field(sphere_group.get(), sphere_field::radius, sphere_count, spheres.radius_m.data());
      write_field(sphere_group.get(), sphere_field::body_id, sphere_count, body_id.data());
      write_polyvertex(sphere_count);
    }
    group.close();
    write_polyvertex(count);
    flush();

    grids.push_back({std::string("/snapshots/") + name, sim.time_s(),
                     static_cast<std::int64_t>(count), static_cast<std::int64_t>(sphere_count)});
    write_xdmf(xdmf_path, path.filename().string(), grids);
  }

  void write_polyvertex(hsize_t count) {
    const std::string name = polyvertex_dataset(static_cast<std::int64_t>(count));
    if (count == 0 || hdf5::has_link(file.get(), name)) return;
    std::vector<std::int32_t> vertices(count);
    std::iota(vertices.begin(), vertices.end(), 0);
    const Handle dataset = hdf5::write_dataset(file.get(), name, {count}, vertices.data());
    hdf5::write_string_attribute(dataset.get(), "unit", "1");
  }

  void append_series(const Diagnostics& d) {
    for (std::size_t c = 0; c < kSeriesColumns.size(); ++c) {
      std::visit(
          [&]<class T>(T Diagnostics::*member) {
            hdf5::append_row(series[c].get(), hdf5::memory_type<T>(), &(d.*member));
          },
          kSeriesColumns[c].field);
    }
    for (std::size_t w = wall_force.size(); w < d.wall_loads.size(); ++w) {
      std::array<Handle, 3>& columns = wall_force.emplace_back();
      for (int axis = 0; axis < 3; ++axis) {
        const std::string name = d.wall_loads[w].name + "_force_" + "xyz"[axis];
        columns[axis] =
            create_column(series_group.get(), name.c_str(), hdf5::file_type<double>(), "N");
      }
    }
    for (std::size_t w = 0; w < d.wall_loads.size(); ++w) {
      for (int axis = 0; axis < 3; ++axis) {
        hdf5::append_row(wall_force[w][axis].get(), hdf5::memory_type<double>(),
                         &d.wall_loads[w].force_n[axis]);
      }
    }
    flush();
  }

  void record_event(double time_s, std::string_view kind, std::string_view text) {
    // Variable-length strings are written as pointers to NUL-terminated text.
    const std::string kind_copy(kind);
    const std::string text_copy(text);
    const char* kind_c = kind_copy.c_str();
    const char* text_c = text_copy.c_str();
    hdf5::append_row(event_time.get(), hdf5::memory_type<double>(), &time_s);
    hdf5::append_row(event_kind.get(), string_type.get(), &kind_c);
    hdf5::append_row(event_text.get(), string_type.get(), &text_c);
    flush();
  }

  void flush() { hdf5::check(H5Fflush(file.get(), H5F_SCOPE_LOCAL), "flushing"); }
};

RunFile::RunFile(const std::filesystem::path& h5_path, std::string_view scene_json)
    : impl_(
          hdf5::about_file(h5_path, [&] { return std::make_unique<Impl>(h5_path, scene_json); })) {}

RunFile::~RunFile() = default;
RunFile::RunFile(RunFile&&) noexcept = default;
RunFile& RunFile::operator=(RunFile&&) noexcept = default;

void RunFile::write_snapshot(const Simulation& sim) {
  hdf5::about_file(impl_->path, [&] { impl_->write_snapshot(sim); });
}

void RunFile::append_series(const Diagnostics& d) {
  hdf5::about_file(impl_->path, [&] { impl_->append_series(d); });
}

void RunFile::record_event(double time_s, std::string_view kind, std::string_view text) {
  hdf5::about_file(impl_->path, [&] { impl_->record_event(time_s, kind, text); });
}

const std::filesystem::path& RunFile::path() const { return impl_->path; }
std::int64_t RunFile::snapshot_count() const {
  return static_cast<std::int64_t>(impl_->grids.size());
}

}  // namespace powderdem::io
