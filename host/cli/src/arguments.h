// What the subcommands share: parsing of argument values, the checks on flags and paths that
// several of them make, and progress lines on stderr.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace windworn {

/// "X,Y,Z": three finite numbers, not all zero. InputError naming `flag` otherwise.
std::array<double, 3> parseVector(const std::string& text, const std::string& flag);

/// InputError("FLAG: problem") for the first of `flags` given on `command`'s line.
void rejectFlags(const CLI::App& command, const std::vector<std::string>& flags,
                 const std::string& problem);

/// True when `a` and `b` name the same file or directory, however spelled (symbolic links,
/// "..", trailing separators, hard links).
bool sameLocation(const std::filesystem::path& a, const std::filesystem::path& b);

/// A progress line on stderr unless `quiet`.
void progress(bool quiet, const std::string& line);

}  // namespace windworn
