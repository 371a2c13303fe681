// Slurm array jobs (see slurm.h): two sbatch scripts and their submission.
#include "windworn/slurm.h"

#include <sys/wait.h>

#include <cstdio>
#include <regex>

#include <fmt/format.h>

#include "arguments.h"
#include "windworn/atomic_file.h"
#include "windworn/error.h"

namespace windworn {
namespace fs = std::filesystem;

void validateSlurmOptions(const SlurmOptions& o) {
  if (!o.enabled) {
    if (o.submit) throw InputError("--submit", "needs --slurm");
    if (o.wait) throw InputError("--wait", "needs --slurm --submit");
    return;
  }
  if (o.tasks < 1 || o.tasks > 10000)
    throw InputError("--tasks", fmt::format("{} outside [1, 10000]", o.tasks));
  if (o.cpus_per_task < 0 || o.cpus_per_task > 4096)
    throw InputError("--cpus-per-task", fmt::format("{} outside [1, 4096]", o.cpus_per_task));
  if (o.wait && !o.submit) throw InputError("--wait", "needs --submit");
  // The values go into #SBATCH lines: one word each, no shell or line syntax.
  const std::regex word("[A-Za-z0-9_.:,+=@-]*");
  for (const auto& [flag, value] : {std::pair{"--mem", &o.mem},
                                    {"--time", &o.time},
                                    {"--partition", &o.partition},
                                    {"--account", &o.account}})
    if (!std::regex_match(*value, word))
      throw InputError(
          flag, fmt::format("'{}' is not a Slurm value (letters, digits, _.:,+=@-)", *value));
}

namespace {

/// The #SBATCH header shared by both scripts; `output` is the log file pattern.
std::string sbatchHeader(const std::string& name, const SlurmOptions& o, const fs::path& output) {
  std::string h = "#!/bin/bash\n";
  h += fmt::format("#SBATCH --job-name={}\n", name);
  h += fmt::format("#SBATCH --output={}\n", output.string());
  if (o.cpus_per_task > 0) h += fmt::format("#SBATCH --cpus-per-task={}\n", o.cpus_per_task);
  if (!o.mem.empty()) h += fmt::format("#SBATCH --mem={}\n", o.mem);
  if (!o.time.empty()) h += fmt::format("#SBATCH --time={}\n", o.time);
  if (!o.partition.empty()) h += fmt::format("#SBATCH --partition={}\n", o.partition);
  if (!o.account.empty()) h += fmt::format("#SBATCH --account={}\n", o.account);
  return h;
}

/// Runs `command` through the shell; its stdout, and the exit status (-1: did not exit).
std::pair<std::string, int> capture(const std::string& command) {
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) throw Error("cannot run: " + command);
  std::string out;
  char buffer[4096];
  size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) out.append(buffer, n);
  const int status = ::pclose(pipe);
  return {out, WIFEXITED(status) ? WEXITSTATUS(status) : -1};
}

/// `sbatch --parsable ARGS SCRIPT`; the job id ("ID" or "ID;CLUSTER" on the first line).
std::string sbatch(const std::string& args, const fs::path& script) {
  const std::string command =
      fmt::format("sbatch --parsable {} {}", args, shellQuote(script.string()));
  const auto [out, code] = capture(command);
  const std::string id = out.substr(0, out.find_first_of(";\n"));
  if (code == 127) throw InputError("sbatch", "not found on the PATH (is this a Slurm host?)");
  if (code != 0 || id.empty() || id.find_first_not_of("0123456789_") != std::string::npos)
    throw InputError(script.string(),
                     fmt::format("sbatch failed (exit {}){}", code, out.empty() ? "" : ": " + out));
  return id;
}

}  // namespace

SlurmScripts writeSlurmScripts(const SlurmJob& job, const SlurmOptions& o) {
  const fs::path dir = fs::absolute(job.directory);
  std::error_code ec;
  fs::create_directories(dir / "logs", ec);
  if (ec) throw InputError(dir.string(), "cannot create the Slurm directory: " + ec.message());
  SlurmScripts s{dir / "array.sbatch", dir / "gather.sbatch"};
  const std::string array =
      sbatchHeader(job.name, o, dir / "logs" / "task.%a.log") +
      fmt::format("#SBATCH --array=0-{}\n", o.tasks - 1) +
      "# One array task per shard: $SLURM_ARRAY_TASK_ID is the shard (0-based).\n"
      "set -euo pipefail\n" +
      job.task_body + "\n";
  const std::string gather =
      sbatchHeader(job.name + "-gather", o, dir / "logs" / "gather.log") +
      "# Submitted with --dependency=afterok:ARRAY_JOB: runs once every shard succeeded.\n"
      "set -euo pipefail\n" +
      job.gather_body + "\n";
  writeFileAtomic(s.array, array);
  writeFileAtomic(s.gather, gather);
  for (const fs::path& p : {s.array, s.gather})
    fs::permissions(p, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add, ec);
  return s;
}

SlurmSubmission submitSlurmScripts(const SlurmScripts& scripts, const SlurmOptions& o) {
  SlurmSubmission job;
  job.array_job = sbatch("", scripts.array);
  job.gather_job =
      sbatch(fmt::format("--dependency=afterok:{}{}", job.array_job, o.wait ? " --wait" : ""),
             scripts.gather);
  return job;
}

fs::path currentExecutable() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error("cannot find the windworn executable (/proc/self/exe): " + ec.message());
  return self;
}

}  // namespace windworn
