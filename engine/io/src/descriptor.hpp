#pragma once
// File descriptors for the writers that must not follow links (powderdem/io/files.hpp).

#include <cstdint>
#include <filesystem>

namespace powderdem::io {

// Owns one file descriptor.
class Descriptor {
 public:
  explicit Descriptor(int fd) : fd_(fd) {}
  ~Descriptor();
  Descriptor(Descriptor&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }
  Descriptor& operator=(Descriptor&& other) noexcept;
  Descriptor(const Descriptor&) = delete;
  Descriptor& operator=(const Descriptor&) = delete;

  int get() const { return fd_; }
  // A name for exactly this open file, for libraries that open files by name (HDF5): opening it
  // reaches this file even if its own name is replaced by a link meanwhile.
  std::filesystem::path proc_path() const;

 private:
  int fd_;
};

// Creates `path` or truncates the regular file there, for reading and writing. Throws LinkRefused
// when `path` is a symbolic link, std::runtime_error (naming the path and the system's reason)
// for any other failure.
Descriptor create_without_following(const std::filesystem::path& path);

// Allocates disk blocks for `bytes` past the end of the file without changing its size, so writes
// that grow the file by up to that much cannot fail for want of space. Returns false where the
// file system cannot (then nothing is reserved); throws NoSpace when there is no room.
bool reserve_beyond_end(const Descriptor& file, std::uint64_t bytes);
// Gives back what reserve_beyond_end kept past the end (at most `bytes`, the largest reservation),
// once nothing more will be written.
void release_beyond_end(const Descriptor& file, std::uint64_t bytes) noexcept;

}  // namespace powderdem::io
