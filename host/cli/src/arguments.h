// What the subcommands share: parsing of argument values and progress lines on stderr.
#pragma once

#include <array>
#include <string>

namespace windworn {

/// "X,Y,Z": three finite numbers, not all zero. InputError naming `flag` otherwise.
std::array<double, 3> parseVector(const std::string& text, const std::string& flag);

/// A progress line on stderr unless `quiet`.
void progress(bool quiet, const std::string& line);

}  // namespace windworn
