#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>

namespace powderdem {

// An invalid configuration: `field_path` names the offending scene field (e.g.
// "materials[0].poisson_ratio").
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string field_path, const std::string& reason)
      : std::runtime_error(field_path + ": " + reason), field_path_(std::move(field_path)) {}
  const std::string& field_path() const { return field_path_; }

 private:
  std::string field_path_;
};

// The run became numerically unstable; the simulation refuses to step further.
// `particle_id` is the stable id of the body that tripped the guard (-1 when none applies).
class SimulationFailure : public std::runtime_error {
 public:
  SimulationFailure(const std::string& what, std::int64_t particle_id, double time_s)
      : std::runtime_error(what), particle_id_(particle_id), time_s_(time_s) {}
  std::int64_t particle_id() const { return particle_id_; }
  double time_s() const { return time_s_; }

 private:
  std::int64_t particle_id_;
  double time_s_;
};

}  // namespace powderdem
