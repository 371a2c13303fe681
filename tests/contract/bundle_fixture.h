// The fixture of the contract tests: a temporary directory and JSON helpers for editing bundles
// the way a user, a foreign tool or a corrupted disk would.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "temp_dir.h"
#include "test_models.h"
#include "windworn/bundle.h"
#include "windworn/error.h"

namespace windworn {
namespace fs = std::filesystem;

class BundleTest : public ::testing::Test {
 protected:
  test::TempDir tmp{"bundle"};
  const fs::path& dir = tmp.path();

  static nlohmann::json load(const fs::path& file) {
    std::ifstream in(file);
    return nlohmann::json::parse(in);
  }
  static void save(const fs::path& file, const nlohmann::json& j, int indent = 2) {
    std::ofstream(file) << j.dump(indent) << "\n";
  }
  /// Saves `j` with a valid self checksum, as a (buggy or foreign) producer would.
  static void saveSealed(const fs::path& file, nlohmann::json j) {
    j.erase("checksum");
    j["checksum"] = textChecksum(j.dump());
    save(file, j);
  }
  /// The InputError message of `f`, or "" when it throws none.
  template <class F>
  static std::string inputError(F f) {
    try {
      f();
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
  StateData someState(int size) {
    StateData s;
    s.step = 3;
    s.displacement = PlanarImage(size, size, 1, 0.25f);
    s.offset = PlanarImage(size, size, 1, 0.0f);
    s.eroded_total = PlanarImage(size, size, 1, 0.0f);
    s.deposited_total = PlanarImage(size, size, 1, 0.0f);
    return s;
  }
};

}  // namespace windworn
