#include "hdf5.hpp"

namespace powderdem::io::hdf5 {

namespace {

herr_t keep_innermost(unsigned, const H5E_error2_t* error, void* client) {
  auto* message = static_cast<std::string*>(client);
  if (message->empty() && error->desc != nullptr) *message = error->desc;
  return 0;
}

Handle scalar_space() { return check(H5Screate(H5S_SCALAR), H5Sclose, "creating a dataspace"); }

Handle open_attribute(hid_t object, const char* name) {
  return check(H5Aopen(object, name, H5P_DEFAULT), H5Aclose,
               std::string("opening attribute '") + name + "'");
}

bool holds_one_value(hid_t attribute) {
  const Handle space = check(H5Aget_space(attribute), H5Sclose, "reading an attribute's shape");
  return H5Sget_simple_extent_npoints(space.get()) == 1;
}

}  // namespace

void Handle::close() {
  if (id_ < 0) return;
  const herr_t status = close_(id_);
  id_ = -1;
  check(status, "closing an HDF5 object");
}

void Handle::reset() noexcept {
  if (id_ >= 0) close_(id_);
  id_ = -1;
}

void fail(std::string_view what) {
  std::string detail;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, keep_innermost, &detail);
  H5Eclear2(H5E_DEFAULT);
  std::string message(what);
  if (!detail.empty()) message += " (HDF5: " + detail + ")";
  throw std::runtime_error(message);
}

Handle check(hid_t id, Handle::Closer close, std::string_view what) {
  if (id < 0) fail(what);
  return Handle(id, close);
}

void check(herr_t status, std::string_view what) {
  if (status < 0) fail(what);
}

Handle string_type() {
  Handle type = check(H5Tcopy(H5T_C_S1), H5Tclose, "creating a string type");
  check(H5Tset_size(type.get(), H5T_VARIABLE), "creating a string type");
  check(H5Tset_cset(type.get(), H5T_CSET_UTF8), "creating a string type");
  return type;
}

Handle create_file(const Descriptor& created) {
  const Handle access =
      check(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "creating file access properties");
  // HDF5 holds an exclusive lock on files open for writing by default, which would keep
  // ParaView and h5py from reading a run while it is being written.
  check(H5Pset_file_locking(access.get(), false, true), "disabling file locking");
  return check(H5Fcreate(created.proc_path().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access.get()),
               H5Fclose, "cannot create the file");
}

Handle open_file_read_only(const std::filesystem::path& path) {
  return check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose,
               "cannot be opened as HDF5 (truncated or damaged)");
}

Handle create_group(hid_t parent, const std::string& name) {
  return check(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
               "creating group '" + name + "'");
}

Handle open_group(hid_t parent, const std::string& name) {
  return check(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), H5Gclose,
               "opening group '" + name + "'");
}

bool has_link(hid_t parent, const std::string& name) {
  const htri_t exists = H5Lexists(parent, name.c_str(), H5P_DEFAULT);
  if (exists < 0) fail("looking up '" + name + "'");
  return exists > 0;
}

std::vector<std::string> link_names(hid_t group) {
  H5G_info_t info;
  check(H5Gget_info(group, &info), "listing a group");
  std::vector<std::string> names;
  for (hsize_t k = 0; k < info.nlinks; ++k) {
    const ssize_t length =
        H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, k, nullptr, 0, H5P_DEFAULT);
    if (length < 0) fail("listing a group");
    std::string name(static_cast<std::size_t>(length) + 1, '\0');
    if (H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, k, name.data(), name.size(),
                           H5P_DEFAULT) < 0) {
      fail("listing a group");
    }
    name.resize(static_cast<std::size_t>(length));
    names.push_back(std::move(name));
  }
  return names;
}

void write_string_attribute(hid_t object, const char* name, std::string_view value) {
  const Handle type = string_type();
  const std::string text(value);
  const char* pointer = text.c_str();
  write_attribute(object, name, type.get(), type.get(), &pointer);
}

std::optional<std::string> read_string_attribute(hid_t object, const char* name) {
  const htri_t exists = H5Aexists(object, name);
  if (exists < 0) fail(std::string("looking up attribute '") + name + "'");
  if (exists == 0) return std::nullopt;
  const Handle attribute = open_attribute(object, name);
  const Handle stored = check(H5Aget_type(attribute.get()), H5Tclose, "reading a type");
  if (H5Tget_class(stored.get()) != H5T_STRING || H5Tis_variable_str(stored.get()) <= 0 ||
      !holds_one_value(attribute.get())) {
    throw std::runtime_error(std::string("attribute '") + name +
                             "' is not a variable-length string");
  }
  const Handle type = string_type();
  char* pointer = nullptr;
  check(H5Aread(attribute.get(), type.get(), &pointer),
        std::string("reading attribute '") + name + "'");
  std::string value = pointer != nullptr ? pointer : "";
  H5free_memory(pointer);
  return value;
}

void write_attribute(hid_t object, const char* name, hid_t file_type, hid_t memory_type,
                     const void* value) {
  const std::string what = std::string("writing attribute '") + name + "'";
  const Handle space = scalar_space();
  const Handle attribute = check(
      H5Acreate2(object, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose, what);
  check(H5Awrite(attribute.get(), memory_type, value), what);
}

std::optional<std::int64_t> read_integer_attribute(hid_t object, const char* name) {
  const htri_t exists = H5Aexists(object, name);
  if (exists < 0) fail(std::string("looking up attribute '") + name + "'");
  if (exists == 0) return std::nullopt;
  const Handle attribute = open_attribute(object, name);
  const Handle stored = check(H5Aget_type(attribute.get()), H5Tclose, "reading a type");
  if (H5Tget_class(stored.get()) != H5T_INTEGER || !holds_one_value(attribute.get())) {
    throw std::runtime_error(std::string("attribute '") + name + "' is not an integer");
  }
  std::int64_t value = 0;
  check(H5Aread(attribute.get(), H5T_NATIVE_INT64, &value),
        std::string("reading attribute '") + name + "'");
  return value;
}

void overwrite_attribute(hid_t object, const char* name, std::int64_t value) {
  const Handle attribute = open_attribute(object, name);
  check(H5Awrite(attribute.get(), H5T_NATIVE_INT64, &value),
        std::string("writing attribute '") + name + "'");
}

Handle write_dataset(hid_t parent, const std::string& name, hid_t file_type, hid_t memory_type,
                     std::initializer_list<hsize_t> dims, const void* data) {
  const std::string what = "writing dataset '" + name + "'";
  const Handle space =
      check(H5Screate_simple(static_cast<int>(dims.size()), dims.begin(), nullptr), H5Sclose, what);
  Handle dataset = check(H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT,
                                    H5P_DEFAULT, H5P_DEFAULT),
                         H5Dclose, what);
  if (H5Sget_simple_extent_npoints(space.get()) > 0) {
    check(H5Dwrite(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), what);
  }
  return dataset;
}

template <class T>
std::vector<T> read_vector(hid_t parent, const std::string& name) {
  const std::string what = "reading dataset '" + name + "'";
  const Handle dataset = check(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose, what);
  const Handle stored = check(H5Dget_type(dataset.get()), H5Tclose, what);
  // Accepting only the exact stored type rules out silent narrowing of a foreign file's data.
  if (H5Tequal(stored.get(), file_type<T>()) <= 0) {
    throw std::runtime_error("dataset '" + name + "' does not hold " +
                             (std::is_same_v<T, double> ? "64-bit floats" : "64-bit integers"));
  }
  const Handle space = check(H5Dget_space(dataset.get()), H5Sclose, what);
  if (H5Sget_simple_extent_ndims(space.get()) != 1) {
    throw std::runtime_error("dataset '" + name + "' is not one-dimensional");
  }
  std::vector<T> values(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.get())));
  if (!values.empty()) {
    check(H5Dread(dataset.get(), memory_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()),
          what);
  }
  return values;
}
template std::vector<double> read_vector<double>(hid_t, const std::string&);
template std::vector<std::int64_t> read_vector<std::int64_t>(hid_t, const std::string&);

template <class T>
std::optional<T> read_last(hid_t parent, const std::string& name) {
  const std::string what = "reading dataset '" + name + "'";
  const Handle dataset = check(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose, what);
  const Handle stored = check(H5Dget_type(dataset.get()), H5Tclose, what);
  if (H5Tequal(stored.get(), file_type<T>()) <= 0) {
    throw std::runtime_error("dataset '" + name + "' is not of the expected type");
  }
  const Handle space = check(H5Dget_space(dataset.get()), H5Sclose, what);
  if (H5Sget_simple_extent_ndims(space.get()) != 1) {
    throw std::runtime_error("dataset '" + name + "' is not one-dimensional");
  }
  hsize_t rows = 0;
  check(H5Sget_simple_extent_dims(space.get(), &rows, nullptr), what);
  if (rows == 0) return std::nullopt;
  const hsize_t last = rows - 1;
  const hsize_t one = 1;
  check(H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, &last, nullptr, &one, nullptr), what);
  const Handle memory_space = check(H5Screate_simple(1, &one, nullptr), H5Sclose, what);
  T value{};
  check(H5Dread(dataset.get(), memory_type<T>(), memory_space.get(), space.get(), H5P_DEFAULT,
                &value),
        what);
  return value;
}
template std::optional<double> read_last<double>(hid_t, const std::string&);
template std::optional<std::int64_t> read_last<std::int64_t>(hid_t, const std::string&);

std::vector<std::string> read_strings(hid_t parent, const std::string& name) {
  const std::string what = "reading dataset '" + name + "'";
  const Handle dataset = check(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose, what);
  const Handle stored = check(H5Dget_type(dataset.get()), H5Tclose, what);
  if (H5Tget_class(stored.get()) != H5T_STRING || H5Tis_variable_str(stored.get()) <= 0) {
    throw std::runtime_error("dataset '" + name + "' does not hold variable-length strings");
  }
  const Handle space = check(H5Dget_space(dataset.get()), H5Sclose, what);
  std::vector<char*> pointers(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.get())));
  if (pointers.empty()) return {};
  const Handle type = string_type();
  check(H5Dread(dataset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, pointers.data()), what);
  std::vector<std::string> texts;
  texts.reserve(pointers.size());
  for (char* pointer : pointers) {
    texts.emplace_back(pointer != nullptr ? pointer : "");
    H5free_memory(pointer);
  }
  return texts;
}

Handle create_extendible(hid_t parent, const std::string& name, hid_t file_type) {
  const std::string what = "creating dataset '" + name + "'";
  const hsize_t empty = 0;
  const hsize_t unlimited = H5S_UNLIMITED;
  const Handle space = check(H5Screate_simple(1, &empty, &unlimited), H5Sclose, what);
  const Handle properties = check(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, what);
  check(H5Pset_chunk(properties.get(), 1, &kChunkRows), what);
  return check(H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT,
                          properties.get(), H5P_DEFAULT),
               H5Dclose, what);
}

void append_row(hid_t dataset, hid_t memory_type, const void* value) {
  constexpr std::string_view what = "appending a row";
  hsize_t rows = 0;
  {
    const Handle space = check(H5Dget_space(dataset), H5Sclose, what);
    check(H5Sget_simple_extent_dims(space.get(), &rows, nullptr), what);
  }
  const hsize_t grown = rows + 1;
  check(H5Dset_extent(dataset, &grown), what);
  const Handle file_space = check(H5Dget_space(dataset), H5Sclose, what);
  const hsize_t one = 1;
  check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, &rows, nullptr, &one, nullptr), what);
  const Handle memory_space = check(H5Screate_simple(1, &one, nullptr), H5Sclose, what);
  check(H5Dwrite(dataset, memory_type, memory_space.get(), file_space.get(), H5P_DEFAULT, value),
        what);
}

}  // namespace powderdem::io::hdf5
