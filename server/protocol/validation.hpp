#pragma once
// Checks of client-supplied values that several commands share. Each throws RequestError naming
// the field path it was given.

#include <cstdint>
#include <filesystem>
#include <string_view>

#include "powderdem/scene/scene.hpp"
#include "powderdem/v1/service.pb.h"

namespace powderdem::server {

inline constexpr std::size_t kMaxIdentifierLength = 64;

// Run ids, checkpoint and bundled-scene names: 1 to 64 letters, digits, '-' or '_', so they are
// safe as file names and cannot climb out of their directory. INVALID_ARGUMENT otherwise.
void require_identifier(std::string_view value, std::string_view field_path);
bool is_identifier(std::string_view value);

// `requested` (relative to `root`, or absolute) as an absolute normal path, symlinks resolved,
// that lies inside `root` (which must be canonical). PERMISSION_DENIED when it lies outside.
std::filesystem::path resolve_inside(const std::filesystem::path& root, std::string_view requested,
                                     std::string_view field_path);
// `path` relative to `root`, for replies; `path` must lie inside it.
std::string relative_to(const std::filesystem::path& root, const std::filesystem::path& path);

// INVALID_ARGUMENT unless finite (and, for the second, >= 0).
double require_finite(double value, std::string_view field_path);
double require_non_negative(double value, std::string_view field_path);

// The scene layer's value for a ParameterValue; INVALID_ARGUMENT when none is set or a number is
// NaN or infinite.
scene::FieldValue to_field_value(const v1::ParameterValue& value, std::string_view field_path);
v1::ParameterValue to_parameter_value(const scene::FieldValue& value);

}  // namespace powderdem::server
