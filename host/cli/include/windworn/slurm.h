// Slurm array jobs (docs/cluster.md): an sbatch script whose array tasks each run one shard of
// the work (`$SLURM_ARRAY_TASK_ID`), a gather script that runs after all of them succeeded
// (`--dependency=afterok:JOB`), and their submission through `sbatch --parsable`.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace windworn {

/// The --slurm flags of `windworn sweep` and `windworn render`.
struct SlurmOptions {
  bool enabled = false;   // --slurm: write the scripts
  int tasks = 1;          // --tasks N: array tasks (shards), [1, 10000]
  int cpus_per_task = 0;  // --cpus-per-task (0: the cluster's default)
  std::string mem;        // --mem, e.g. 4G
  std::string time;       // --time, e.g. 01:00:00
  std::string partition;  // --partition
  std::string account;    // --account
  bool submit = false;    // --submit: sbatch the scripts
  bool wait = false;      // --wait: block until the gather job ends (sbatch --wait)
};

/// Checks the options (InputError naming the flag); `--submit`/`--wait` need `--slurm`.
void validateSlurmOptions(const SlurmOptions& options);

/// One piece of work for Slurm: `task_body` runs in every array task (bash, with
/// $SLURM_ARRAY_TASK_ID set), `gather_body` once after all tasks succeeded.
struct SlurmJob {
  std::string name;                 // job name, e.g. windworn-sweep
  std::filesystem::path directory;  // where the scripts and logs go (DIR/slurm)
  std::string task_body;
  std::string gather_body;
};

/// The paths of the written scripts.
struct SlurmScripts {
  std::filesystem::path array, gather;
};

/// Writes DIR/array.sbatch and DIR/gather.sbatch (atomically, executable); logs go to
/// DIR/logs/task.N.log (one per array task) and DIR/logs/gather.log.
SlurmScripts writeSlurmScripts(const SlurmJob& job, const SlurmOptions& options);

/// The job ids of a submission.
struct SlurmSubmission {
  std::string array_job, gather_job;
};

/// Submits the array script, then the gather script with --dependency=afterok:ARRAY (and
/// --wait when options.wait). InputError when sbatch is missing, refuses or fails.
SlurmSubmission submitSlurmScripts(const SlurmScripts& scripts, const SlurmOptions& options);

/// The absolute path of the running windworn executable (what the scripts run).
std::filesystem::path currentExecutable();

}  // namespace windworn
