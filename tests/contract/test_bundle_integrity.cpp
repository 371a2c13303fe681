// Bundle integrity: the manifest and state.json are sealed by their own checksum, the commit
// exchanges directories in one step, killed runs' temporaries are cleaned up, old format
// versions are still read, and every error names the file it is about.
#include <gtest/gtest.h>

#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

#include "bundle_fixture.h"
#include "windworn/bundle.h"
#include "windworn/error.h"

namespace windworn {
namespace {

using Integrity = BundleTest;

TEST_F(Integrity, EditedManifestNumberIsRejected) {
  writeModelBundle(dir / "m", testing::flatPatch(24));
  nlohmann::json j = load(dir / "m/manifest.json");
  j["max_displacement"] = 0.25;
  save(dir / "m/manifest.json", j);
  EXPECT_EQ(
      inputError([&] { readModelBundle(dir / "m"); }),
      (dir / "m/manifest.json").string() + ": checksum mismatch (corrupted or modified bundle)");
}

TEST_F(Integrity, ReformattedManifestIsAccepted) {
  writeModelBundle(dir / "m", testing::flatPatch(24));
  save(dir / "m/manifest.json", load(dir / "m/manifest.json"), 4);  // same values, new layout
  EXPECT_NO_THROW(readModelBundle(dir / "m"));
}

TEST_F(Integrity, EditedStateStepIsRejected) {
  writeModelBundle(dir / "m", testing::flatPatch(24));
  writeStateBundle(dir / "s", readModelBundle(dir / "m"), someState(24), {});
  nlohmann::json j = load(dir / "s/state.json");
  j["step"] = 4;
  save(dir / "s/state.json", j);
  const ModelBundle m = readModelBundle(dir / "s");
  EXPECT_EQ(inputError([&] { readState(dir / "s", m); }),
            (dir / "s/state.json").string() + ": checksum mismatch (corrupted or modified bundle)");
}

TEST_F(Integrity, ModelWithoutBboxIsAnError) {
  ModelBundle m = testing::flatPatch(24);
  m.bbox = {};
  m.manifest.erase("bbox");
  EXPECT_THROW(m.diagonal(), InputError);
  EXPECT_THROW(writeModelBundle(dir / "m", m), InputError);
  EXPECT_FALSE(fs::exists(dir / "m"));

  // A bundle on disk whose (sealed) manifest lacks it: a clear error, not a diagonal of 1.
  writeModelBundle(dir / "m", testing::flatPatch(24));
  nlohmann::json j = load(dir / "m/manifest.json");
  j.erase("bbox");
  saveSealed(dir / "m/manifest.json", j);
  EXPECT_EQ(inputError([&] { readModelBundle(dir / "m"); }),
            (dir / "m/manifest.json").string() + ": bbox missing (field bbox)");
}

TEST_F(Integrity, TypedBboxAndDiagonal) {
  writeModelBundle(dir / "m", testing::flatPatch(30, 0.01));
  const ModelBundle m = readModelBundle(dir / "m");
  EXPECT_DOUBLE_EQ(m.bbox.max[0], 0.3);
  EXPECT_NEAR(m.diagonal(), std::sqrt(2.0) * 0.3, 1e-12);
}

TEST_F(Integrity, JsonTypeErrorsAreInputErrorsNamingTheFile) {
  writeModelBundle(dir / "m", testing::flatPatch(24));
  const fs::path file = dir / "m/manifest.json";
  const nlohmann::json good = load(file);
  for (const auto& [key, value] :
       std::vector<std::pair<std::string, nlohmann::json>>{{"format", 5},
                                                           {"format_version", "two"},
                                                           {"atlas", "big"},
                                                           {"checksums", nlohmann::json::array()},
                                                           {"bbox", {{"min", 1}}}}) {
    nlohmann::json j = good;
    j[key] = value;
    saveSealed(file, j);
    const std::string error = inputError([&] { readModelBundle(dir / "m"); });
    EXPECT_EQ(error.rfind(file.string() + ": ", 0), 0u) << key << ": " << error;
  }
  nlohmann::json j = good;
  j["checksums"]["seams.bin"] = 17;  // not a string
  saveSealed(file, j);
  EXPECT_EQ(inputError([&] { readModelBundle(dir / "m"); }),
            file.string() + ": no checksum for seams.bin");
}

TEST_F(Integrity, StateFormatVersionIsChecked) {
  writeModelBundle(dir / "m", testing::flatPatch(24));
  writeStateBundle(dir / "s", readModelBundle(dir / "m"), someState(24), {});
  nlohmann::json j = load(dir / "s/state.json");
  j["format_version"] = 99;
  saveSealed(dir / "s/state.json", j);
  const ModelBundle m = readModelBundle(dir / "s");
  const std::string error = inputError([&] { readState(dir / "s", m); });
  EXPECT_EQ(error.rfind((dir / "s/state.json").string() + ": unsupported format_version 99", 0), 0u)
      << error;
}

TEST_F(Integrity, MissingStateChecksumNamesStateJson) {
  writeModelBundle(dir / "m", testing::flatPatch(24));
  writeStateBundle(dir / "s", readModelBundle(dir / "m"), someState(24), {});
  nlohmann::json j = load(dir / "s/state.json");
  j["checksums"].erase("state/offset.exr");
  saveSealed(dir / "s/state.json", j);
  const ModelBundle m = readModelBundle(dir / "s");
  EXPECT_EQ(inputError([&] { readState(dir / "s", m); }),
            (dir / "s/state.json").string() + ": no checksum for state/offset.exr");
}

TEST_F(Integrity, SeamTableIsLittleEndian) {
  ModelBundle m = testing::flatPatch(40);
  m.seams.resize(1);
  m.seams[0] = SeamEntry{0x0501u, {5, 6, 7, 8}, {1.0f, 0, 0, 0}};
  writeModelBundle(dir / "m", m);
  std::ifstream in(dir / "m/seams.bin", std::ios::binary);
  std::vector<unsigned char> b((std::istreambuf_iterator<char>(in)), {});
  ASSERT_EQ(b.size(), 8u + 8u + 36u);
  EXPECT_EQ(0, std::memcmp(b.data(), "WWSEAM1\0", 8));
  EXPECT_EQ(b[8], 1);      // count, least significant byte first
  EXPECT_EQ(b[16], 0x01);  // dst 0x0501
  EXPECT_EQ(b[17], 0x05);
  EXPECT_EQ(b[19], 0x00);
  EXPECT_EQ(b[20], 5);                              // src[0]
  const unsigned char one[4] = {0, 0, 0x80, 0x3f};  // 1.0f
  EXPECT_EQ(0, std::memcmp(b.data() + 36, one, 4));
  EXPECT_EQ(readModelBundle(dir / "m").seams[0].dst, 0x0501u);
}

TEST_F(Integrity, VersionOneBundlesAreStillRead) {
  // A version 1 bundle: no manifest checksum, file checksums with the old offset basis.
  writeModelBundle(dir / "m", testing::flatPatch(24));
  nlohmann::json j = load(dir / "m/manifest.json");
  j.erase("checksum");
  j["format_version"] = 1;
  for (auto& [name, sum] : j["checksums"].items())
    sum = fileChecksum(dir / "m" / name, kLegacyFnvOffsetBasis);
  save(dir / "m/manifest.json", j);
  const ModelBundle m = readModelBundle(dir / "m");
  EXPECT_EQ(m.width, 24);

  // A state written from it is all version 2 (the model part is written anew, not copied).
  writeStateBundle(dir / "s", m, someState(24), {});
  EXPECT_EQ(load(dir / "s/manifest.json")["format_version"], kBundleFormatVersion);
  EXPECT_NO_THROW(readState(dir / "s", readModelBundle(dir / "s")));

  // A version 1 file whose checksum was computed with the new basis is corrupt for a v1 reader.
  j["checksums"]["seams.bin"] = fileChecksum(dir / "m/seams.bin");
  save(dir / "m/manifest.json", j);
  EXPECT_NE(inputError([&] { readModelBundle(dir / "m"); }), "");
}

TEST_F(Integrity, CommitNeverLeavesTheFinalNameEmpty) {
  writeModelBundle(dir / "m", testing::flatPatch(16));
  std::atomic<bool> done{false};
  std::atomic<int> missing{0}, looks{0};
  std::thread reader([&] {
    while (!done) {
      if (!fs::exists(dir / "m/manifest.json")) ++missing;
      ++looks;
    }
  });
  for (int i = 0; i < 60; ++i) writeModelBundle(dir / "m", testing::flatPatch(16));
  done = true;
  reader.join();
  EXPECT_GT(looks.load(), 0);
  EXPECT_EQ(missing.load(), 0) << "the final name was empty " << missing << " of " << looks
                               << " times";
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename(), "m");
}

TEST_F(Integrity, StaleTemporariesOfKilledRunsAreRemoved) {
  // PID 2^31 - 2 exists on no Linux system (pid_max <= 2^22); our own PID is alive.
  const fs::path dead = dir / ".m.tmp-2147483646-0-123";
  const fs::path alive = dir / (".m.tmp-" + std::to_string(getpid()) + "-999-1");
  const fs::path other = dir / ".other.tmp-2147483646-0-1";
  for (const fs::path& p : {dead, alive, other}) fs::create_directories(p / "state");
  std::ofstream(dead / "manifest.json") << "{}";
  writeModelBundle(dir / "m", testing::flatPatch(16));
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(alive));  // a concurrent writer's: left alone
  EXPECT_TRUE(fs::exists(other));  // another output's: not ours to remove
  EXPECT_EQ(removeStaleTemporaries(dir / "other"), 1);
  writeFileAtomic(dir / "profile.json", "{}");
  fs::create_directories(dir / ".profile.json.tmp-2147483646-1-1");
  writeFileAtomic(dir / "profile.json", "{}");
  EXPECT_FALSE(fs::exists(dir / ".profile.json.tmp-2147483646-1-1"));
}

TEST_F(Integrity, StateOverItsOwnModelIsRefused) {
  writeModelBundle(dir / "m", testing::flatPatch(16));
  const ModelBundle m = readModelBundle(dir / "m");
  const std::string error = inputError([&] { writeStateBundle(dir / "m", m, someState(16), {}); });
  EXPECT_EQ(error.rfind((dir / "m").string() + ": is the model bundle being simulated", 0), 0u)
      << error;
  EXPECT_FALSE(isStateBundle(dir / "m"));
  EXPECT_NO_THROW(readModelBundle(dir / "m"));
}

}  // namespace
}  // namespace windworn
