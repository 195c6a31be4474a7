#pragma once
// The runs of the server, keyed by id. Used from the router thread only; the workers it owns
// run on their own threads.

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "session/run_worker.hpp"

namespace powderdem::server {

class RunRegistry {
 public:
  RunRegistry(RunEnvironment& environment, std::size_t max_runs);
  ~RunRegistry();  // stops every run and waits for it

  // Whether a new run may start, under `requested` when not empty. Refuses (RESOURCE_EXHAUSTED)
  // when --max-runs runs exist, and (FAILED_PRECONDITION) an id taken by a live run or by the
  // files of an earlier one in the data directory.
  void check_new_run(std::string_view requested, std::string_view field_path);
  // Starts the run's worker, first giving it a fresh id "run-<n>" when it has none.
  void launch(RunLaunch launch);

  // NOT_FOUND for an unknown id, INVALID_ARGUMENT for a missing or malformed one.
  RunWorker& find(std::string_view run_id, std::string_view field_path);
  // Every run, by id: those with a worker, and the STOPPED ones.
  std::vector<v1::RunInfo> list() const;
  // Stops the run; its worker answers `request` once its files are finished.
  void remove(std::string_view run_id, std::string_view field_path, const RequestContext& request);
  // Joins workers that have retired.
  void reap();
  void stop_all();

 private:
  RunEnvironment& environment_;
  std::size_t max_runs_;
  std::map<std::string, std::unique_ptr<RunWorker>, std::less<>> runs_;
  bool taken(const std::string& run_id) const;

  // Deleted runs whose workers are still finishing their files.
  std::vector<std::unique_ptr<RunWorker>> stopping_;
  // Runs with files in the data directory and no worker: found at start-up, or deleted since.
  std::map<std::string, v1::RunInfo, std::less<>> stopped_;
  std::uint64_t next_number_ = 1;
};

}  // namespace powderdem::server
