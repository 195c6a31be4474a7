#include "protocol/validation.hpp"

#include <cmath>
#include <sstream>

#include "protocol/status.hpp"

namespace powderdem::server {

namespace fs = std::filesystem;

bool is_identifier(std::string_view value) {
  if (value.empty() || value.size() > kMaxIdentifierLength) return false;
  for (const char c : value) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '-' || c == '_';
    if (!ok) return false;
  }
  return true;
}

void require_identifier(std::string_view value, std::string_view field_path) {
  if (is_identifier(value)) return;
  throw_invalid(std::string(field_path), "must be 1 to " + std::to_string(kMaxIdentifierLength) +
                                             " letters, digits, '-' or '_'");
}

fs::path resolve_inside(const fs::path& root, std::string_view requested,
                        std::string_view field_path) {
  if (requested.empty()) throw_invalid(std::string(field_path), "required");
  if (requested.find('\0') != std::string_view::npos) {
    throw_invalid(std::string(field_path), "contains a NUL byte");
  }
  const fs::path given(requested);
  std::error_code error;
  const fs::path resolved = fs::weakly_canonical(given.is_absolute() ? given : root / given, error);
  const fs::path relative = error ? fs::path("..") : resolved.lexically_relative(root);
  if (relative.empty() || *relative.begin() == "..") {
    throw_status(v1::STATUS_CODE_PERMISSION_DENIED, std::string(field_path),
                 "'" + std::string(requested) + "' lies outside the server's data directory");
  }
  // Resolving followed every link that leads somewhere; one still on the path leads nowhere.
  fs::path reached = root;
  for (const fs::path& part : relative) {
    reached /= part;
    if (fs::is_symlink(fs::symlink_status(reached, error))) {
      std::ostringstream message;
      message << "'" << relative_to(root, reached) << "' is a symbolic link to '"
              << fs::read_symlink(reached, error).string() << "', which does not exist";
      throw_status(v1::STATUS_CODE_FAILED_PRECONDITION, std::string(field_path), message.str());
    }
  }
  return resolved;
}

std::string relative_to(const fs::path& root, const fs::path& path) {
  return path.lexically_relative(root).generic_string();
}

double require_finite(double value, std::string_view field_path) {
  if (!std::isfinite(value)) {
    std::ostringstream message;
    message << "must be a finite number, got " << value;
    throw_invalid(std::string(field_path), message.str());
  }
  return value;
}

double require_non_negative(double value, std::string_view field_path) {
  if (!(require_finite(value, field_path) >= 0.0)) {
    std::ostringstream message;
    message << "must be >= 0, got " << value;
    throw_invalid(std::string(field_path), message.str());
  }
  return value;
}

scene::FieldValue to_field_value(const v1::ParameterValue& value, std::string_view field_path) {
  switch (value.kind_case()) {
    case v1::ParameterValue::kNumber:
      return require_finite(value.number(), std::string(field_path) + ".number");
    case v1::ParameterValue::kInteger: return value.integer();
    case v1::ParameterValue::kFlag: return value.flag();
    case v1::ParameterValue::kText: return value.text();
    case v1::ParameterValue::KIND_NOT_SET: break;
  }
  throw_invalid(std::string(field_path), "required: set number, integer, flag or text");
}

v1::ParameterValue to_parameter_value(const scene::FieldValue& value) {
  v1::ParameterValue out;
  std::visit(
      [&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, double>) out.set_number(v);
        if constexpr (std::is_same_v<T, std::int64_t>) out.set_integer(v);
        if constexpr (std::is_same_v<T, bool>) out.set_flag(v);
        if constexpr (std::is_same_v<T, std::string>) out.set_text(v);
      },
      value);
  return out;
}

}  // namespace powderdem::server
