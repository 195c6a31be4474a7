#pragma once
// The slice of the HDF5 C API the writers need, with handles that close themselves and errors
// that become exceptions instead of stack dumps on stderr.

#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "descriptor.hpp"
#include "powderdem/io/files.hpp"

namespace powderdem::io::hdf5 {

// Owns one hid_t and closes it with the matching H5?close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);

  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), close_(closer) {}
  ~Handle() { reset(); }
  Handle(Handle&& other) noexcept : id_(other.id_), close_(other.close_) { other.id_ = -1; }
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = other.id_;
      close_ = other.close_;
      other.id_ = -1;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;

  hid_t get() const { return id_; }
  // Closes now and reports failure, where the destructor would have to swallow it.
  void close();

 private:
  void reset() noexcept;

  hid_t id_ = -1;
  Closer close_ = nullptr;
};

// Throws std::runtime_error(`what` + the innermost HDF5 error message).
[[noreturn]] void fail(std::string_view what);
Handle check(hid_t id, Handle::Closer close, std::string_view what);
void check(herr_t status, std::string_view what);

// Runs `body` with HDF5's automatic error printing off, and prefixes any std::runtime_error it
// throws with `file` (but LinkRefused, which names it already), so every message names the file
// it is about; LinkRefused and NoSpace keep their types.
template <class Body>
decltype(auto) about_file(const std::filesystem::path& file, Body&& body) {
  H5E_auto2_t printer = nullptr;
  void* printer_data = nullptr;
  H5Eget_auto2(H5E_DEFAULT, &printer, &printer_data);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  struct Restore {
    H5E_auto2_t printer;
    void* data;
    ~Restore() { H5Eset_auto2(H5E_DEFAULT, printer, data); }
  } restore{printer, printer_data};
  try {
    return body();
  } catch (const LinkRefused&) {
    throw;  // names the path already, and keeps its type for the caller
  } catch (const NoSpace& e) {
    throw NoSpace(file.string() + ": " + e.what());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(file.string() + ": " + e.what());
  }
}

// Element types: the file always holds little-endian IEEE doubles and two's-complement integers,
// which on the hosts we run on are also the memory types, so values pass through unconverted.
template <class T>
hid_t memory_type() {
  if constexpr (std::is_same_v<T, double>) return H5T_NATIVE_DOUBLE;
  if constexpr (std::is_same_v<T, std::int64_t>) return H5T_NATIVE_INT64;
  if constexpr (std::is_same_v<T, std::int32_t>) return H5T_NATIVE_INT32;
}
template <class T>
hid_t file_type() {
  if constexpr (std::is_same_v<T, double>) return H5T_IEEE_F64LE;
  if constexpr (std::is_same_v<T, std::int64_t>) return H5T_STD_I64LE;
  if constexpr (std::is_same_v<T, std::int32_t>) return H5T_STD_I32LE;
}
// Variable-length UTF-8: stored on the global heap, so long texts (a scene) have no size limit,
// and h5py reads them as str.
Handle string_type();

// A new HDF5 file in the file `created` refers to (create_without_following made it): HDF5 opens
// files by name and would follow a link planted at the name.
Handle create_file(const Descriptor& created);
Handle open_file_read_only(const std::filesystem::path& path);
Handle create_group(hid_t parent, const std::string& name);
Handle open_group(hid_t parent, const std::string& name);
bool has_link(hid_t parent, const std::string& name);
std::vector<std::string> link_names(hid_t group);

void write_string_attribute(hid_t object, const char* name, std::string_view value);
std::optional<std::string> read_string_attribute(hid_t object, const char* name);
void write_attribute(hid_t object, const char* name, hid_t file_type, hid_t memory_type,
                     const void* value);
template <class T>
void write_attribute(hid_t object, const char* name, T value) {
  write_attribute(object, name, file_type<T>(), memory_type<T>(), &value);
}
std::optional<std::int64_t> read_integer_attribute(hid_t object, const char* name);
// A new value for an existing integer attribute.
void overwrite_attribute(hid_t object, const char* name, std::int64_t value);

// A fixed-size dataset of `dims` holding `data` (row-major). Returned open for attributes.
Handle write_dataset(hid_t parent, const std::string& name, hid_t file_type, hid_t memory_type,
                     std::initializer_list<hsize_t> dims, const void* data);
template <class T>
Handle write_dataset(hid_t parent, const std::string& name, std::initializer_list<hsize_t> dims,
                     const T* data) {
  return write_dataset(parent, name, file_type<T>(), memory_type<T>(), dims, data);
}
// A 1-D dataset of T whose elements read back bit for bit; throws when it holds another type.
template <class T>
std::vector<T> read_vector(hid_t parent, const std::string& name);

// The last element of a 1-D dataset of T, nullopt when it is empty; throws for another type.
template <class T>
std::optional<T> read_last(hid_t parent, const std::string& name);
// A 1-D dataset of variable-length strings.
std::vector<std::string> read_strings(hid_t parent, const std::string& name);

// A 1-D dataset that starts empty and grows one row per append_row(), in chunks of this many
// rows, each allocated on disk as a whole.
// 1024 rows: 8 KiB of doubles, few enough chunks for long series, small enough that a short run
// wastes little.
inline constexpr hsize_t kChunkRows = 1024;
Handle create_extendible(hid_t parent, const std::string& name, hid_t file_type);
void append_row(hid_t dataset, hid_t memory_type, const void* value);

}  // namespace powderdem::io::hdf5
