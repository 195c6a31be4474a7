#pragma once
// Where runs keep their files in the data directory (docs/protocol.md, "The data directory"), and
// the runs found there that no worker holds: deleted ones and those of an earlier server, which
// ListRuns shows as STOPPED and Restore continues from one of their checkpoints.

#include <filesystem>
#include <string>
#include <vector>

#include "powderdem/v1/service.pb.h"

namespace powderdem::server {

class Logger;

// Relative to the data directory.
std::filesystem::path run_directory(const std::string& run_id);
std::filesystem::path run_file(const std::string& run_id);  // its HDF5 file, run.h5
std::filesystem::path checkpoint_file(const std::string& run_id, const std::string& name);

// The names of the checkpoints in the run's directory (regular files <name>.h5 with an identifier
// for a name; links are left out), in name order.
std::vector<std::string> checkpoint_names(const std::filesystem::path& data_dir,
                                          const std::string& run_id);

// The RunInfo (state STOPPED) of the run whose files are at runs/<run_id>, read from its run
// file; a run file that cannot be read leaves the figures 0 and says so in `failure`.
v1::RunInfo stopped_run_info(const std::filesystem::path& data_dir, const std::string& run_id);

// Every run directory in the data directory: a real directory named by an identifier that holds
// a run file. Anything else under runs/ is skipped (and logged at warn when it is a link).
std::vector<v1::RunInfo> find_stopped_runs(const std::filesystem::path& data_dir, Logger& logger);

}  // namespace powderdem::server
