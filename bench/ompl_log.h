#pragma once

// Writes an OMPL benchmark log (the text format read by OMPL's ompl_benchmark_statistics.py and
// Planner Arena; grammar in OMPL's doc/markdown/benchmark.md): one experiment, that is one scene,
// with one "planner" per configuration, one line of properties per run and the progress section
// (time, best cost, solved) sampled on the run's progress grid.

#include <string>
#include <vector>

#include "bench_run.h"

namespace pto::bench {

struct ConfigRuns {
  Config config;
  std::vector<std::string> settings;  ///< "name = value" lines, the planner's common properties
  std::vector<RunRecord> runs;
};

struct Experiment {
  std::string name;          ///< the scene id
  std::string setup;         ///< free text, one or more lines
  std::string start_date;    ///< "YYYY-MM-DD HH:MM:SS" UTC
  double time_limit = 0.0;   ///< seconds per run
  double memory_limit = 0.0; ///< MB per run, 0: none
  int run_count = 0;
  int first_seed = 1;
  double total_time = 0.0;   ///< seconds spent on the whole experiment
  std::vector<double> grid;  ///< progress sample times
  std::vector<ConfigRuns> configs;
};

/// Writes the log; false when the file cannot be written.
[[nodiscard]] bool writeOmplLog(const std::string& path, const Experiment& experiment);

/// The host name, or "unknown".
[[nodiscard]] std::string hostName();
/// The current UTC time as "YYYY-MM-DD HH:MM:SS".
[[nodiscard]] std::string utcNow();

}  // namespace pto::bench
