#include "powderdem/io/checkpoint.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>

#include "hdf5.hpp"

namespace powderdem::io {

namespace {

using hdf5::Handle;

constexpr std::string_view kFormat = "powderdem-checkpoint";
constexpr std::int64_t kFormatVersion = 1;

template <class T>
void check_names(const std::map<std::string, std::vector<T>>& arrays) {
  for (const auto& entry : arrays) {
    const std::string& name = entry.first;
    if (name.empty() || name == "." || name.find('/') != std::string::npos) {
      throw std::invalid_argument("checkpoint array name '" + name +
                                  "' is not usable as an HDF5 dataset name");
    }
  }
}

// rename() is only atomic against a crash once the data it publishes has reached the disk, and
// the rename itself only once the directory has.
void sync_to_disk(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  const bool synced = fd >= 0 && ::fsync(fd) == 0;
  const int error = errno;
  if (fd >= 0) ::close(fd);
  if (!synced) {
    throw std::runtime_error("cannot sync " + path.string() + ": " + std::strerror(error));
  }
}

// Headers and names of the datasets, beyond their values.
constexpr std::uint64_t kMetadataBytes = 1 << 20;

std::uint64_t archive_bytes(const StateArchive& state) {
  std::uint64_t bytes = 0;
  for (const auto& [name, values] : state.reals) bytes += values.size() * sizeof(double) + 1024;
  for (const auto& [name, values] : state.integers) {
    bytes += values.size() * sizeof(std::int64_t) + 1024;
  }
  return bytes;
}

template <class T>
void write_arrays(hid_t file, const char* group_name,
                  const std::map<std::string, std::vector<T>>& arrays) {
  const Handle group = hdf5::create_group(file, group_name);
  for (const auto& [name, values] : arrays) {
    hdf5::write_dataset(group.get(), name, {hsize_t(values.size())}, values.data());
  }
}

template <class T>
std::map<std::string, std::vector<T>> read_arrays(hid_t file, const char* group_name) {
  if (!hdf5::has_link(file, group_name)) {
    throw std::runtime_error(std::string("damaged checkpoint: no group /") + group_name);
  }
  const Handle group = hdf5::open_group(file, group_name);
  std::map<std::string, std::vector<T>> arrays;
  for (const std::string& name : hdf5::link_names(group.get())) {
    arrays[name] = hdf5::read_vector<T>(group.get(), name);
  }
  return arrays;
}

// Distinguishes "this is something else" from "this is a damaged HDF5 file" before HDF5 is asked,
// whose own message would be the same for both. Our checkpoints carry no user block, so the
// signature sits at offset 0.
void require_hdf5_signature(const std::filesystem::path& path) {
  std::error_code error;
  if (!std::filesystem::exists(path, error)) throw std::runtime_error("no such checkpoint file");
  if (!std::filesystem::is_regular_file(path, error))
    throw std::runtime_error("not a regular file");
  constexpr std::array<char, 8> kSignature{'\x89', 'H', 'D', 'F', '\r', '\n', '\x1a', '\n'};
  std::array<char, 8> head{};
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open the file for reading");
  in.read(head.data(), head.size());
  if (in.gcount() == 0) throw std::runtime_error("the file is empty, not a checkpoint");
  if (in.gcount() < std::streamsize(head.size()) || head != kSignature) {
    throw std::runtime_error("not an HDF5 file, so not a powderdem checkpoint");
  }
}

}  // namespace

void write_checkpoint(const std::filesystem::path& path, std::string_view scene_json,
                      const StateArchive& state) {
  check_names(state.reals);
  check_names(state.integers);
  std::filesystem::path temporary = path;
  temporary += ".partial";
  hdf5::about_file(path, [&] {
    try {
      const Descriptor created = create_without_following(temporary);
      // A full disk is refused before HDF5 holds data it cannot write.
      reserve_beyond_end(created, archive_bytes(state) + kMetadataBytes);
      Handle file = hdf5::create_file(created);
      hdf5::write_string_attribute(file.get(), "format", kFormat);
      hdf5::write_attribute(file.get(), "format_version", kFormatVersion);
      hdf5::write_string_attribute(file.get(), "scene", scene_json);
      write_arrays(file.get(), "reals", state.reals);
      write_arrays(file.get(), "integers", state.integers);
      file.close();
      sync_to_disk(temporary);
      std::filesystem::rename(temporary, path);
      sync_to_disk(path.has_parent_path() ? path.parent_path() : std::filesystem::path("."));
    } catch (...) {
      std::error_code ignored;
      std::filesystem::remove(temporary, ignored);
      throw;
    }
  });
}

Checkpoint read_checkpoint(const std::filesystem::path& path) {
  return hdf5::about_file(path, [&] {
    require_hdf5_signature(path);
    const Handle file = hdf5::open_file_read_only(path);
    const std::optional<std::string> format = hdf5::read_string_attribute(file.get(), "format");
    if (!format) throw std::runtime_error("not a powderdem checkpoint (no 'format' attribute)");
    if (*format != kFormat) {
      throw std::runtime_error("not a powderdem checkpoint (format is '" + *format + "')");
    }
    const std::optional<std::int64_t> version =
        hdf5::read_integer_attribute(file.get(), "format_version");
    if (version != kFormatVersion) {
      throw std::runtime_error("checkpoint format version " +
                               (version ? std::to_string(*version) : std::string("missing")) +
                               " is not the version this build reads (" +
                               std::to_string(kFormatVersion) + ")");
    }
    std::optional<std::string> scene = hdf5::read_string_attribute(file.get(), "scene");
    if (!scene) throw std::runtime_error("damaged checkpoint: no 'scene' attribute");
    Checkpoint checkpoint;
    checkpoint.scene_json = std::move(*scene);
    checkpoint.state.reals = read_arrays<double>(file.get(), "reals");
    checkpoint.state.integers = read_arrays<std::int64_t>(file.get(), "integers");
    return checkpoint;
  });
}

}  // namespace powderdem::io
