#include "session/stream.hpp"

#include <algorithm>
#include <bit>
#include <cstring>
#include <limits>
#include <sstream>

#include "protocol/status.hpp"
#include "protocol/validation.hpp"

namespace powderdem::server {

// Payloads are the machine's own float and int arrays, declared little-endian in the header.
static_assert(std::endian::native == std::endian::little,
              "stream payloads assume a little-endian host");

namespace {

template <class T>
std::string raw_bytes(const std::vector<T>& values) {
  std::string bytes(values.size() * sizeof(T), '\0');
  if (!values.empty()) std::memcpy(bytes.data(), values.data(), bytes.size());
  return bytes;
}

void describe_array(v1::FrameHeader& header, std::string_view name, std::string_view dtype, int nz,
                    int nx) {
  v1::ArrayDescriptor* array = header.add_arrays();
  array->set_name(std::string(name));
  array->set_dtype(std::string(dtype));
  array->add_shape(nz);
  array->add_shape(nx);
}

}  // namespace

namespace {

// Room for a frame's topic and serialized FrameHeader beside its payload.
constexpr std::size_t kFrameHeaderAllowance = 4096;

double require_interval(double interval_s, double dt_s, const std::string& field_path) {
  require_non_negative(interval_s, field_path);
  if (interval_s > 0.0 && interval_s < dt_s) {
    std::ostringstream message;
    message << "must be 0 (off) or at least the run's time step " << dt_s << " s, got "
            << interval_s << " s";
    throw_invalid(field_path, message.str());
  }
  return interval_s;
}

}  // namespace

v1::StreamSettings resolve_stream_settings(const v1::StreamSettings& settings,
                                           std::string_view run_id, const Domain& domain,
                                           const StreamBounds& bounds,
                                           std::string_view field_path) {
  const std::string field(field_path);
  v1::StreamSettings out;
  out.set_run_id(std::string(run_id));
  out.set_temperature_interval_s(require_interval(settings.temperature_interval_s(), bounds.dt_s,
                                                  field + ".temperature_interval_s"));
  out.set_diagnostics_interval_s(require_interval(settings.diagnostics_interval_s(), bounds.dt_s,
                                                  field + ".diagnostics_interval_s"));
  const analysis::TemperatureGrid grid =
      resolve_grid(settings.temperature_grid(), domain, field + ".temperature_grid");
  // A temperature frame carries a float32 mean and an int32 count per bin, plus its header.
  const std::size_t payload_bytes =
      static_cast<std::size_t>(grid.nx) * static_cast<std::size_t>(grid.nz) * 8;
  if (out.temperature_interval_s() > 0.0 &&
      payload_bytes + kFrameHeaderAllowance > bounds.max_frame_bytes) {
    throw_status(v1::STATUS_CODE_INVALID_ARGUMENT, field + ".temperature_grid",
                 "a temperature frame of " + std::to_string(grid.nx) + " x " +
                     std::to_string(grid.nz) + " bins takes " + std::to_string(payload_bytes) +
                     " bytes, over the server's stream frame limit of " +
                     std::to_string(bounds.max_frame_bytes) + " bytes (--max-stream-frame)");
  }
  *out.mutable_temperature_grid() = to_proto(grid);
  return out;
}

std::string_view topic_name(Topic topic) {
  switch (topic) {
    case Topic::kTemperature: return "temperature";
    case Topic::kDiagnostics: return "diagnostics";
    case Topic::kEvents: return "events";
  }
  return "events";
}

void StreamSchedule::configure(const v1::StreamSettings& settings, double time_s, double dt_s) {
  // An interval of 0 turns its topic off: an infinite interval is never due.
  auto interval = [dt_s](double interval_s) {
    return interval_s > 0.0 ? std::max(interval_s, dt_s) : std::numeric_limits<double>::infinity();
  };
  temperature_.restart(time_s, interval(settings.temperature_interval_s()));
  diagnostics_.restart(time_s, interval(settings.diagnostics_interval_s()));
}

bool StreamSchedule::due(Topic topic, const Simulation& sim) const {
  const io::Cadence& c = topic == Topic::kTemperature ? temperature_ : diagnostics_;
  return topic != Topic::kEvents && c.due(sim.time_s(), sim.dt_s());
}

void StreamSchedule::published(Topic topic, const Simulation& sim) {
  // Due times stepped over are skipped rather than sent late in a burst.
  (topic == Topic::kTemperature ? temperature_ : diagnostics_).written(sim.time_s(), sim.dt_s());
}

std::int64_t StreamSchedule::steps_until_due(const Simulation& sim) const {
  return std::min(temperature_.steps_until_due(sim.time_s(), sim.dt_s()),
                  diagnostics_.steps_until_due(sim.time_s(), sim.dt_s()));
}

v1::FrameHeader StreamFrames::header(Topic topic, double time_s, std::int64_t step) {
  v1::FrameHeader h;
  h.set_run_id(run_id_);
  h.set_seq(seq_[static_cast<int>(topic)]++);
  h.set_sim_time_s(time_s);
  h.set_step(step);
  h.set_topic(std::string(topic_name(topic)));
  return h;
}

StreamMessage StreamFrames::finish(Topic topic, const v1::FrameHeader& h,
                                   std::vector<std::string> payloads) const {
  return {"run/" + run_id_ + "/" + std::string(topic_name(topic)), h.SerializeAsString(),
          std::move(payloads)};
}

StreamMessage StreamFrames::temperature(const Simulation& sim, const v1::TemperatureGridSpec& grid,
                                        const analysis::BinnedTemperature& field) {
  v1::FrameHeader h = header(Topic::kTemperature, sim.time_s(), sim.step_index());
  *h.mutable_temperature_grid() = grid;
  describe_array(h, "mean_temperature_k", "<f4", grid.nz(), grid.nx());
  describe_array(h, "count", "<i4", grid.nz(), grid.nx());
  const std::vector<float> mean(field.mean_temperature_k.begin(), field.mean_temperature_k.end());
  std::vector<std::int32_t> count(field.count.size());
  std::transform(field.count.begin(), field.count.end(), count.begin(), [](std::int64_t n) {
    return static_cast<std::int32_t>(
        std::min<std::int64_t>(n, std::numeric_limits<std::int32_t>::max()));
  });
  return finish(Topic::kTemperature, h, {raw_bytes(mean), raw_bytes(count)});
}

StreamMessage StreamFrames::diagnostics(const Simulation& sim, const v1::Diagnostics& diagnostics) {
  v1::FrameHeader h = header(Topic::kDiagnostics, sim.time_s(), sim.step_index());
  *h.mutable_diagnostics() = diagnostics;
  return finish(Topic::kDiagnostics, h, {});
}

StreamMessage StreamFrames::event(double time_s, std::int64_t step, std::string_view kind,
                                  std::string_view text) {
  v1::FrameHeader h = header(Topic::kEvents, time_s, step);
  h.mutable_event()->set_kind(std::string(kind));
  h.mutable_event()->set_text(std::string(text));
  return finish(Topic::kEvents, h, {});
}

}  // namespace powderdem::server
