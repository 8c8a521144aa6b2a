#include "ompl_log.h"

#include <unistd.h>

#include <cmath>
#include <ctime>
#include <fstream>
#include <sstream>

namespace pto::bench {

namespace {

// Run properties: name with its type, in the order of runValues().
const std::vector<std::string> kRunProperties = {
    "time REAL", "memory REAL", "solved BOOLEAN", "status ENUM",
    "time to first complete tree REAL", "best cost REAL", "iterations INTEGER",
    "graph states INTEGER", "graph motions INTEGER", "belief nodes INTEGER",
    "observation edges INTEGER", "observation queries INTEGER", "renders INTEGER",
    "time sampling REAL", "time collision REAL", "time observation REAL",
    "time dynamic programme REAL", "time extraction REAL"};

// The values of pto::core::PlanStatus, in order.
const char* const kStatusEnum = "status|Complete|Incomplete|No solution|Invalid start";

std::string real(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return "inf";
  std::ostringstream out;
  out.precision(9);
  out << v;
  return out.str();
}

std::vector<std::string> runValues(const RunRecord& r) {
  return {real(r.stats.elapsed),
          real(static_cast<double>(r.peak_rss_kb) / 1024.0),
          r.complete ? "1" : "0",
          std::to_string(r.status),
          r.stats.first_complete >= 0.0 ? real(r.stats.first_complete) : "",
          r.complete ? real(r.final_cost) : "",
          std::to_string(r.stats.iterations),
          std::to_string(r.stats.vertices),
          std::to_string(r.stats.edges),
          std::to_string(r.stats.belief_nodes),
          std::to_string(r.stats.observation_edges),
          std::to_string(r.stats.observation_queries),
          std::to_string(r.stats.renders),
          real(r.stats.time_sampling),
          real(r.stats.time_collision),
          real(r.stats.time_observation),
          real(r.stats.time_dp),
          real(r.stats.time_extraction)};
}

std::string cpuInfo() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  int cores = 0;
  std::string model;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      ++cores;
      if (model.empty()) model = line.substr(line.find(':') + 2);
    }
  }
  return std::to_string(cores) + " x " + (model.empty() ? "unknown CPU" : model);
}

}  // namespace

std::string hostName() {
  char name[256] = {};
  return gethostname(name, sizeof(name) - 1) == 0 ? std::string(name) : "unknown";
}

std::string utcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm {};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%d %H:%M:%S", &tm);
  return text;
}

bool writeOmplLog(const std::string& path, const Experiment& e) {
  std::ofstream out(path);
  if (!out) return false;
  out << "pto version " << PTO_VERSION << "\n";
  out << "Experiment " << e.name << "\n";
  out << "Running on " << hostName() << "\n";
  out << "Starting at " << e.start_date << "\n";
  out << "<<<|\n" << e.setup << (e.setup.empty() || e.setup.back() != '\n' ? "\n" : "") << "|>>>\n";
  out << "<<<|\n" << cpuInfo() << "\n|>>>\n";
  out << e.first_seed << " is the random seed\n";
  out << real(e.time_limit) << " seconds per run\n";
  out << real(e.memory_limit) << " MB per run\n";
  out << e.run_count << " runs per planner\n";
  out << real(e.total_time) << " seconds spent to collect the data\n";
  out << "1 enum type\n" << kStatusEnum << "\n";
  out << e.configs.size() << " planners\n";
  for (const auto& c : e.configs) {
    out << "pto_" << c.config.name << "\n";
    out << c.settings.size() << " common properties\n";
    for (const auto& s : c.settings) out << s << "\n";
    out << kRunProperties.size() << " properties for each run\n";
    for (const auto& p : kRunProperties) out << p << "\n";
    out << c.runs.size() << " runs\n";
    for (const auto& r : c.runs) {
      for (const auto& v : runValues(r)) out << v << "; ";
      out << "\n";
    }
    out << "3 progress properties for each run\ntime REAL\nbest cost REAL\nsolved BOOLEAN\n";
    out << c.runs.size() << " runs\n";
    for (const auto& r : c.runs) {
      for (std::size_t k = 0; k < e.grid.size() && k < kGridPoints; ++k) {
        const bool solved = r.cost_at[k] >= 0.0;
        // ompl_benchmark_statistics.py reads every progress value with float(): no blanks.
        out << real(e.grid[k]) << "," << (solved ? real(r.cost_at[k]) : "inf") << ","
            << (solved ? 1 : 0) << ",;";
      }
      out << "\n";
    }
    out << ".\n";
  }
  return static_cast<bool>(out);
}

}  // namespace pto::bench
