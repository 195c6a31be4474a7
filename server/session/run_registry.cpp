#include "session/run_registry.hpp"

#include <filesystem>

#include "protocol/status.hpp"
#include "protocol/validation.hpp"
#include "session/data_directory.hpp"

namespace powderdem::server {

namespace {

v1::RunInfo as_stopped(v1::RunInfo info) {
  info.set_state(v1::RUN_STATE_STOPPED);
  info.set_threads(0);
  info.set_steps_per_second(0.0);
  return info;
}

}  // namespace

RunRegistry::RunRegistry(RunEnvironment& environment, std::size_t max_runs)
    : environment_(environment), max_runs_(max_runs) {
  for (v1::RunInfo& info : find_stopped_runs(environment_.data_dir, environment_.logger)) {
    std::string id = info.run_id();
    stopped_.emplace(std::move(id), std::move(info));
  }
}

RunRegistry::~RunRegistry() { stop_all(); }

bool RunRegistry::taken(const std::string& run_id) const {
  // Whatever is there, a dangling link included, is not the new run's to write into.
  return runs_.count(run_id) > 0 || std::filesystem::exists(std::filesystem::symlink_status(
                                        environment_.data_dir / "runs" / run_id));
}

void RunRegistry::check_new_run(std::string_view requested, std::string_view field_path) {
  reap();
  if (runs_.size() >= max_runs_) {
    throw_status(v1::STATUS_CODE_RESOURCE_EXHAUSTED, "",
                 "the server holds its limit of " + std::to_string(max_runs_) +
                     " runs (--max-runs); delete one first");
  }
  if (requested.empty()) return;
  require_identifier(requested, field_path);
  const std::string id(requested);
  if (runs_.count(id) > 0) {
    throw_status(v1::STATUS_CODE_FAILED_PRECONDITION, std::string(field_path),
                 "a run with this id exists");
  }
  if (taken(id)) {
    throw_status(v1::STATUS_CODE_FAILED_PRECONDITION, std::string(field_path),
                 "the data directory already holds the files of a run with this id (runs/" + id +
                     "); choose another id");
  }
}

void RunRegistry::launch(RunLaunch launch) {
  if (launch.run_id.empty()) {
    do launch.run_id = "run-" + std::to_string(next_number_++);
    while (taken(launch.run_id));
  }
  std::string id = launch.run_id;
  launch.request.run_id = id;  // a generated id shows in the log line of the reply
  runs_.emplace(std::move(id), std::make_unique<RunWorker>(environment_, std::move(launch)));
}

RunWorker& RunRegistry::find(std::string_view run_id, std::string_view field_path) {
  if (run_id.empty()) throw_invalid(std::string(field_path), "required");
  require_identifier(run_id, field_path);
  const auto it = runs_.find(run_id);
  if (it == runs_.end() || it->second->retired()) {
    throw_status(v1::STATUS_CODE_NOT_FOUND, std::string(field_path),
                 "no run '" + std::string(run_id) + "'");
  }
  return *it->second;
}

std::vector<v1::RunInfo> RunRegistry::list() const {
  std::map<std::string, v1::RunInfo> by_id;
  for (const auto& [id, info] : stopped_) by_id.emplace(id, info);
  for (const auto& worker : stopping_)
    by_id.emplace(worker->info().run_id(), as_stopped(worker->info()));
  for (const auto& [id, worker] : runs_) {
    if (!worker->retired()) by_id.emplace(id, worker->info());
  }
  std::vector<v1::RunInfo> infos;
  for (auto& [id, info] : by_id) infos.push_back(std::move(info));
  return infos;
}

void RunRegistry::remove(std::string_view run_id, std::string_view field_path,
                         const RequestContext& request) {
  RunWorker& worker = find(run_id, field_path);
  // The worker may retire between find() and here (its run failed to open); then nobody would
  // answer the order, so the request is refused as for any retired run.
  if (!worker.stop({"the run was deleted", request})) {
    throw_status(v1::STATUS_CODE_NOT_FOUND, std::string(field_path),
                 "no run '" + std::string(run_id) + "'");
  }
  const auto it = runs_.find(run_id);
  stopping_.push_back(std::move(it->second));
  runs_.erase(it);
}

void RunRegistry::reap() {
  std::erase_if(runs_, [](const auto& entry) { return entry.second->retired(); });
  std::erase_if(stopping_, [this](const auto& worker) {
    if (!worker->retired()) return false;
    // A run deleted while it was created, whose creation then failed, left no files.
    const std::string id = worker->info().run_id();
    if (std::filesystem::exists(environment_.data_dir / run_file(id))) {
      stopped_.insert_or_assign(id, as_stopped(worker->info()));
    }
    return true;
  });
}

void RunRegistry::stop_all() {
  // Order every stop first, so the runs finish their files in parallel.
  for (auto& [id, worker] : runs_) worker->stop({kShutdownReason, std::nullopt});
  runs_.clear();
  stopping_.clear();
}

}  // namespace powderdem::server
