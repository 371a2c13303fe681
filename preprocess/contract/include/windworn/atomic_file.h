// Atomic outputs: every file or directory windworn writes goes to a temporary sibling first and
// is renamed onto its final name, so a reader sees the complete new output or the previous one,
// never a half-written one, and never a moment with nothing at the final name.
#pragma once

#include <filesystem>
#include <string>

namespace windworn {

/// A fresh temporary sibling path for `final_path` (same directory, so rename is atomic):
/// `.NAME.tmp-PID-COUNTER-TIME`.
std::filesystem::path temporarySibling(const std::filesystem::path& final_path);

/// Removes the temporaries that earlier runs left beside `final_path` when they were killed
/// mid-write: siblings named `.NAME.tmp-PID-*` whose process PID no longer exists. Temporaries
/// of live processes (a concurrent writer) are left alone. Returns how many were removed.
int removeStaleTemporaries(const std::filesystem::path& final_path);

/// Writes a text file atomically. InputError when the directory is missing or not writable.
void writeFileAtomic(const std::filesystem::path& file, const std::string& text);

/// Puts directory `tmp` at `dir`: when `dir` exists the two are exchanged in one step
/// (renameat2 RENAME_EXCHANGE) and the old one, now at `tmp`, is removed; on a file system
/// without the exchange, the old one is moved aside first. The last step of every bundle write.
void commitDirectory(const std::filesystem::path& tmp, const std::filesystem::path& dir);

}  // namespace windworn
