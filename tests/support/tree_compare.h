// Comparing two output trees file by file, byte for byte: the check that the pieces of split
// work (shards, frame ranges, Slurm array tasks) add up to exactly what one run makes.
#pragma once

#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

namespace windworn::test {

inline std::string fileBytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

/// The regular files under `root` (relative paths), leaving out the top-level entries named in
/// `skip` (e.g. "slurm": scripts and logs, "windworn.log": a test's own log).
inline std::set<std::string> treeFiles(const std::filesystem::path& root,
                                       const std::set<std::string>& skip = {}) {
  std::set<std::string> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root)) {
    const std::filesystem::path rel = e.path().lexically_relative(root);
    if (skip.count(rel.begin()->string()) || !e.is_regular_file()) continue;
    files.insert(rel.string());
  }
  return files;
}

/// What differs between the trees `expected` and `actual`: one line per file missing from
/// either or with other bytes. Empty when they are identical.
inline std::vector<std::string> treeDifferences(const std::filesystem::path& expected,
                                                const std::filesystem::path& actual,
                                                const std::set<std::string>& skip = {}) {
  std::vector<std::string> diffs;
  const std::set<std::string> a = treeFiles(expected, skip), b = treeFiles(actual, skip);
  for (const std::string& f : a)
    if (!b.count(f))
      diffs.push_back("missing: " + f);
    else if (fileBytes(expected / f) != fileBytes(actual / f))
      diffs.push_back("differs: " + f);
  for (const std::string& f : b)
    if (!a.count(f)) diffs.push_back("extra: " + f);
  return diffs;
}

}  // namespace windworn::test
