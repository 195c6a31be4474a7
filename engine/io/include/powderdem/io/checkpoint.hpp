#pragma once
// Checkpoints: the scene and a Simulation's StateArchive in one HDF5 file, stored bit for bit, so
// `Simulation(config, read_checkpoint(p).state)` continues exactly where save_state() left off.

#include <filesystem>
#include <string>
#include <string_view>

#include "powderdem/simulation.hpp"

namespace powderdem::io {

// Writes beside `path` first and renames over it once the data is on disk, so `path` holds either
// the previous checkpoint or this one, never a torn mix. Archive names must be non-empty and
// free of '/'; anything else throws std::invalid_argument. I/O failures throw std::runtime_error.
void write_checkpoint(const std::filesystem::path& path, std::string_view scene_json,
                      const StateArchive& state);

struct Checkpoint {
  std::string scene_json;
  StateArchive state;
};

// Throws std::runtime_error naming the path and the reason when the file is missing, is not
// HDF5, is damaged, or is not a powderdem checkpoint of a version this build reads.
Checkpoint read_checkpoint(const std::filesystem::path& path);

}  // namespace powderdem::io
