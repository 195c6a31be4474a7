// Scene files: the Protobuf JSON mapping of v1::Scene, read strictly.

#include <google/protobuf/descriptor.h>
#include <google/protobuf/util/json_util.h>

#include <fstream>
#include <sstream>
#include <system_error>

#include "powderdem/scene/scene.hpp"
#include "scene_internal.hpp"

namespace powderdem::scene {
namespace internal {
namespace {

bool ends_with(std::string_view text, std::string_view suffix) {
  return text.size() >= suffix.size() && text.substr(text.size() - suffix.size()) == suffix;
}

// The parser names types the way google.protobuf.Any does; say what the JSON should have held.
std::string describe_expected_type(std::string_view type) {
  if (type == "TYPE_DOUBLE" || type == "TYPE_FLOAT") return "a number";
  if (type == "TYPE_INT64" || type == "TYPE_INT32") return "an integer";
  if (type == "TYPE_UINT64" || type == "TYPE_UINT32") return "a non-negative integer";
  if (type == "TYPE_BOOL") return "true or false";
  if (type == "TYPE_STRING") return "a string";
  constexpr std::string_view type_url = "type.googleapis.com/";
  if (type.substr(0, type_url.size()) == type_url) type.remove_prefix(type_url.size());
  const auto* pool = google::protobuf::DescriptorPool::generated_pool();
  if (const auto* message = pool->FindMessageTypeByName(std::string(type))) {
    return "a JSON object (" + message->name() + ")";
  }
  if (const auto* enumeration = pool->FindEnumTypeByName(std::string(type))) {
    std::string names;
    for (int v = 0; v < enumeration->value_count(); ++v) {
      names += (v ? ", " : "") + enumeration->value(v)->name();
    }
    return "one of " + names;
  }
  return std::string(type);
}

// The parser reports "(materials[1].poisson_ratio): invalid value "abc" for type TYPE_DOUBLE",
// "(blade) speeed_m_per_s: Cannot find field." or a syntax error with the line and a caret.
ConfigError translate_parse_error(std::string_view message, std::string_view prefix) {
  constexpr std::string_view unknown_suffix = ": Cannot find field.";
  if (ends_with(message, unknown_suffix)) {
    std::string_view body = message.substr(0, message.size() - unknown_suffix.size());
    std::string location;
    if (!body.empty() && body.front() == '(') {
      const auto close = body.find(") ");
      if (close != std::string_view::npos) {
        location = std::string(body.substr(1, close - 1));
        body.remove_prefix(close + 2);
      }
    }
    return ConfigError(join(prefix, join(location, body)), "unknown field");
  }
  if (!message.empty() && message.front() == '(') {
    const auto close = message.find("): ");
    if (close != std::string_view::npos) {
      std::string path = join(prefix, message.substr(1, close - 1));
      std::string_view reason = message.substr(close + 3);
      constexpr std::string_view oneof_marker = "Cannot set '";
      if (const auto at = reason.find(oneof_marker); at != std::string_view::npos) {
        const auto begin = at + oneof_marker.size();
        const auto end = reason.find('\'', begin);
        return ConfigError(join(path, reason.substr(begin, end - begin)),
                           "another member of the same oneof is already set; give only one");
      }
      constexpr std::string_view value_marker = "invalid value ";
      constexpr std::string_view type_marker = " for type ";
      const auto type_at = reason.rfind(type_marker);
      if (reason.substr(0, value_marker.size()) == value_marker &&
          type_at != std::string_view::npos) {
        const auto value = reason.substr(value_marker.size(), type_at - value_marker.size());
        return ConfigError(std::move(path),
                           "expected " +
                               describe_expected_type(reason.substr(type_at + type_marker.size())) +
                               ", got " + std::string(value));
      }
      return ConfigError(path.empty() ? "json" : std::move(path), std::string(reason));
    }
  }
  return ConfigError(prefix.empty() ? "json" : std::string(prefix),
                     "invalid JSON: " + std::string(message));
}

}  // namespace

void parse_json_into(std::string_view json, google::protobuf::Message& message,
                     std::string_view prefix) {
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  message.Clear();
  const auto status = google::protobuf::util::JsonStringToMessage(
      google::protobuf::StringPiece(json.data(), json.size()), &message, options);
  if (!status.ok())
    throw translate_parse_error(std::string_view(status.message().data(), status.message().size()),
                                prefix);
}

void parse_json_file_into(const std::filesystem::path& path, google::protobuf::Message& message,
                          std::uintmax_t max_bytes) {
  std::error_code error;
  if (std::filesystem::is_directory(path, error))
    throw ConfigError("file", "cannot read " + path.string() + ": it is a directory");
  const auto bytes = std::filesystem::file_size(path, error);
  if (!error && bytes > max_bytes) {
    throw ConfigError("file", path.string() + " is larger than the " +
                                  std::to_string(max_bytes >> 20) + " MiB a file may be");
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  if (in) text << in.rdbuf();
  if (!in || in.bad()) throw ConfigError("file", "cannot read " + path.string());
  try {
    parse_json_into(text.str(), message, "");
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    throw ConfigError(e.field_path(),
                      what.substr(e.field_path().size() + 2) + " (in " + path.string() + ")");
  }
}

std::string message_to_json(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.preserve_proto_field_names = true;
  std::string json;
  const auto status = google::protobuf::util::MessageToJsonString(message, &json, options);
  if (!status.ok()) {
    throw ConfigError(message.GetDescriptor()->name(),
                      std::string(status.message().data(), status.message().size()));
  }
  return json;
}

}  // namespace internal

v1::Scene parse_scene_json(std::string_view json) {
  v1::Scene scene;
  internal::parse_json_into(json, scene, "");
  return scene;
}

v1::Scene load_scene_file(const std::filesystem::path& path) {
  v1::Scene scene;
  internal::parse_json_file_into(path, scene);
  return scene;
}

std::string scene_to_json(const v1::Scene& scene) { return internal::message_to_json(scene); }

}  // namespace powderdem::scene
