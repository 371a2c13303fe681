// Argument values, flag and path checks, progress lines (see arguments.h).
#include "arguments.h"

#include <cmath>
#include <cstdio>
#include <iostream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "windworn/error.h"

namespace windworn {
namespace fs = std::filesystem;

std::array<double, 3> parseVector(const std::string& text, const std::string& flag) {
  std::array<double, 3> v{};
  char tail = 0;
  if (std::sscanf(text.c_str(), "%lf,%lf,%lf%c", &v[0], &v[1], &v[2], &tail) != 3)
    throw InputError(flag + ": expected X,Y,Z (three comma-separated numbers), got '" + text + "'");
  for (double c : v)
    if (!std::isfinite(c)) throw InputError(flag + ": components must be finite");
  if (std::hypot(v[0], v[1], v[2]) < 1e-12) throw InputError(flag + ": must be a non-zero vector");
  return v;
}

void rejectFlags(const CLI::App& command, const std::vector<std::string>& flags,
                 const std::string& problem) {
  for (const std::string& flag : flags)
    if (command.count(flag) > 0) throw InputError(flag, problem);
}

bool sameLocation(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (fs::equivalent(a, b, ec)) return true;
  const fs::path ca = fs::weakly_canonical(a, ec);
  if (ec) return false;
  const fs::path cb = fs::weakly_canonical(b, ec);
  if (ec) return false;
  return ca.lexically_normal() == cb.lexically_normal();
}

void addSlurmFlags(CLI::App& command, SlurmOptions& o) {
  const std::string group = "Slurm (docs/cluster.md)";
  command.add_flag("--slurm", o.enabled, "Write an sbatch array script and a gather script")
      ->group(group);
  command.add_option("--tasks", o.tasks, "Array tasks (shards)")->group(group);
  command.add_option("--cpus-per-task", o.cpus_per_task, "sbatch --cpus-per-task")->group(group);
  command.add_option("--mem", o.mem, "sbatch --mem (e.g. 4G)")->group(group);
  command.add_option("--time", o.time, "sbatch --time (e.g. 01:00:00)")->group(group);
  command.add_option("--partition", o.partition, "sbatch --partition")->group(group);
  command.add_option("--account", o.account, "sbatch --account")->group(group);
  command.add_flag("--submit", o.submit, "Submit the scripts with sbatch")->group(group);
  command.add_flag("--wait", o.wait, "With --submit: wait until the gather job ends")->group(group);
}

int finishSlurmJob(const SlurmJob& job, const SlurmOptions& o, bool json) {
  const SlurmScripts scripts = writeSlurmScripts(job, o);
  nlohmann::json summary = {{"array_script", scripts.array.string()},
                            {"gather_script", scripts.gather.string()},
                            {"tasks", o.tasks}};
  progress(false, fmt::format("windworn: wrote {} ({} tasks) and {}", scripts.array.string(),
                              o.tasks, scripts.gather.string()));
  if (o.submit) {
    const SlurmSubmission jobs = submitSlurmScripts(scripts, o);
    summary["array_job"] = jobs.array_job;
    summary["gather_job"] = jobs.gather_job;
    progress(false,
             fmt::format("windworn: submitted array job {} and gather job {}{}", jobs.array_job,
                         jobs.gather_job, o.wait ? " (finished)" : " (afterok)"));
  }
  if (json) std::cout << summary.dump() << std::endl;
  return 0;
}

std::string shellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

void progress(bool quiet, const std::string& line) {
  if (!quiet) std::cerr << line << std::endl;
}

}  // namespace windworn
