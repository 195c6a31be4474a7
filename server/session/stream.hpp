#pragma once
// What a run publishes and when. Cadences are in simulated time: a topic is due at the step
// nearest each multiple of its interval after it was configured, by the run files' io::Cadence
// rules. Frames are multipart [topic][FrameHeader][payload...] as stream.proto describes.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "powderdem/config.hpp"
#include "powderdem/io/cadence.hpp"
#include "powderdem/simulation.hpp"
#include "powderdem/v1/stream.pb.h"
#include "session/temperature_grid.hpp"
#include "transport/frames.hpp"

namespace powderdem::server {

// What a run's stream settings are checked against.
struct StreamBounds {
  double dt_s;                  // the run's time step: no topic is due more often
  std::size_t max_frame_bytes;  // --max-stream-frame
};

// The settings with the run id and a resolved temperature grid; INVALID_ARGUMENT under
// `field_path` for a non-finite interval, one neither 0 (off) nor at least the time step (a
// topic is published at most once a step), a bad grid and one whose frame would be larger than
// the frame cap.
v1::StreamSettings resolve_stream_settings(const v1::StreamSettings& settings,
                                           std::string_view run_id, const Domain& domain,
                                           const StreamBounds& bounds, std::string_view field_path);

enum class Topic { kTemperature, kDiagnostics, kEvents };
std::string_view topic_name(Topic topic);

// When the periodic topics are next due.
class StreamSchedule {
 public:
  // Counts anew from time_s. An interval under the time step dt_s counts as dt_s, so that the
  // due times advance by at least a step and their count stays within the run's step count
  // (the time step may have grown since the settings were checked).
  void configure(const v1::StreamSettings& settings, double time_s, double dt_s);
  bool due(Topic topic, const Simulation& sim) const;
  // After publishing `topic` at the simulation's current time.
  void published(Topic topic, const Simulation& sim);
  // Steps until the next due topic, for bounding a stepping chunk; huge when nothing streams.
  std::int64_t steps_until_due(const Simulation& sim) const;

 private:
  io::Cadence temperature_;  // never due until configured
  io::Cadence diagnostics_;
};

// Assigns per-topic sequence numbers (0, 1, 2, ...) and builds the frames of one run.
class StreamFrames {
 public:
  explicit StreamFrames(std::string run_id) : run_id_(std::move(run_id)) {}

  StreamMessage temperature(const Simulation& sim, const v1::TemperatureGridSpec& grid,
                            const analysis::BinnedTemperature& field);
  StreamMessage diagnostics(const Simulation& sim, const v1::Diagnostics& diagnostics);
  StreamMessage event(double time_s, std::int64_t step, std::string_view kind,
                      std::string_view text);

 private:
  v1::FrameHeader header(Topic topic, double time_s, std::int64_t step);
  StreamMessage finish(Topic topic, const v1::FrameHeader& header,
                       std::vector<std::string> payloads) const;

  std::string run_id_;
  std::uint64_t seq_[3] = {0, 0, 0};
};

}  // namespace powderdem::server
