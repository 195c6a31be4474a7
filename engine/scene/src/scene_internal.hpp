#pragma once
// Pieces shared by the scene layer's translation units.

#include <google/protobuf/message.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "powderdem/v1/scene.pb.h"

namespace powderdem::scene::internal {

// The scene with every default written out: optional fields set, empty references replaced by
// the name they stand for, a default material added when none is listed. Never throws: values
// that cannot be defaulted (an unknown name) stay as they are for the validator to report.
// resolve_scene validates this form, so its error paths are the user's paths.
v1::Scene with_defaults(const v1::Scene& scene);

// The diameter a material's restitution target refers to unless the scene gives one: the mean of
// the mean diameters of the populations made of it, else Table 1's D50 of 29.6 um.
double reference_diameter_m(const v1::Scene& scene, const std::string& material);

// "materials[0]" style path pieces.
std::string indexed(std::string_view name, std::size_t index);
std::string join(std::string_view parent, std::string_view field);

struct PathStep {
  std::string field;
  std::optional<int> index;
};
// Throws ConfigError(path, ...) when the path is malformed.
std::vector<PathStep> parse_field_path(std::string_view path);
std::string format_field_path(const std::vector<PathStep>& steps, std::size_t count);

// Parses JSON into `message` strictly; on failure throws ConfigError whose field path is
// `prefix` joined with the path the parser reported.
void parse_json_into(std::string_view json, google::protobuf::Message& message,
                     std::string_view prefix);

// Reads a file of at most `max_bytes` and parses it into `message` strictly; errors name the
// field path and the file.
void parse_json_file_into(const std::filesystem::path& path, google::protobuf::Message& message,
                          std::uintmax_t max_bytes = std::uintmax_t{64} << 20);

// Pretty JSON with the proto field names.
std::string message_to_json(const google::protobuf::Message& message);

// The shortest text that reads back as the same double: "0.5", "1e-07".
std::string format_number(double value);

}  // namespace powderdem::scene::internal
