// What the subcommands share: parsing of argument values, the checks on flags and paths that
// several of them make, and progress lines on stderr.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "windworn/slurm.h"

namespace windworn {

/// "X,Y,Z": three finite numbers, not all zero. InputError naming `flag` otherwise.
std::array<double, 3> parseVector(const std::string& text, const std::string& flag);

/// InputError("FLAG: problem") for the first of `flags` given on `command`'s line.
void rejectFlags(const CLI::App& command, const std::vector<std::string>& flags,
                 const std::string& problem);

/// True when `a` and `b` name the same file or directory, however spelled (symbolic links,
/// "..", trailing separators, hard links).
bool sameLocation(const std::filesystem::path& a, const std::filesystem::path& b);

/// The --slurm flags (resources, --submit, --wait) on `command`, into `options`.
void addSlurmFlags(CLI::App& command, SlurmOptions& options);

/// Writes `job`'s scripts and, with --submit, submits them; progress on stderr, a JSON summary
/// (scripts, job ids) on stdout when `json`. Returns the exit code.
int finishSlurmJob(const SlurmJob& job, const SlurmOptions& options, bool json);

/// `s` single-quoted for the shell (sh and bash).
std::string shellQuote(const std::string& s);

/// A progress line on stderr unless `quiet`.
void progress(bool quiet, const std::string& line);

}  // namespace windworn
