// Bundle format: lossless round trip of every map, checksums that catch corruption, atomic
// replacement of an existing bundle, and errors that name the file.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "bundle_fixture.h"

namespace windworn {
namespace {

using Bundle = BundleTest;

bool sameFloats(const PlanarImage& a, const PlanarImage& b) {
  return a.width == b.width && a.height == b.height && a.channels == b.channels &&
         std::memcmp(a.data.data(), b.data.data(), a.data.size() * sizeof(float)) == 0;
}

TEST_F(Bundle, ModelRoundTripsLosslessly) {
  ModelBundle m = testing::flatPatch(40);
  m.surface_derivatives.at(7, 5, 6) = 1.2345678e-7f;  // a value that half floats would lose
  m.material[3] = 7;
  writeModelBundle(dir / "m", m);
  const ModelBundle r = readModelBundle(dir / "m");
  EXPECT_EQ(r.width, 40);
  EXPECT_EQ(r.gutter, 2);
  EXPECT_FLOAT_EQ(r.max_displacement, m.max_displacement);
  EXPECT_TRUE(sameFloats(r.base_position, m.base_position));
  EXPECT_TRUE(sameFloats(r.base_normal, m.base_normal));
  EXPECT_TRUE(sameFloats(r.displacement, m.displacement));
  EXPECT_TRUE(sameFloats(r.original_normal, m.original_normal));
  EXPECT_TRUE(sameFloats(r.surface_derivatives, m.surface_derivatives));
  EXPECT_EQ(r.material, m.material);
  EXPECT_EQ(r.valid, m.valid);
  ASSERT_EQ(r.seams.size(), m.seams.size());
  EXPECT_EQ(0, std::memcmp(r.seams.data(), m.seams.data(), m.seams.size() * sizeof(SeamEntry)));
  EXPECT_EQ(r.base_mesh.position_indices, m.base_mesh.position_indices);
  EXPECT_EQ(r.base_mesh.uvs, m.base_mesh.uvs);
  EXPECT_EQ(r.base_mesh.normals, m.base_mesh.normals);
  EXPECT_EQ(r.manifest["checksums"].size(), 9u);
}

TEST_F(Bundle, StateRoundTripsAndCopiesTheModel) {
  writeModelBundle(dir / "m", testing::flatPatch(32));
  const ModelBundle m = readModelBundle(dir / "m");
  StateData s;
  s.step = 7;
  s.info["curvature_scale"] = 0.1234567890123;
  s.displacement = PlanarImage(32, 32, 1, 0.25f);
  s.offset = PlanarImage(32, 32, 1, -1e-9f);
  s.eroded_total = PlanarImage(32, 32, 1, 3.0f);
  s.deposited_total = PlanarImage(32, 32, 1, 4.0f);
  writeStateBundle(dir / "s", m, s, {{"curvature", PlanarImage(32, 32, 1, 0.5f)}});
  const ModelBundle m2 = readModelBundle(dir / "s");
  const StateData r = readState(dir / "s", m2);
  EXPECT_TRUE(isStateBundle(dir / "s"));
  EXPECT_FALSE(isStateBundle(dir / "m"));
  EXPECT_EQ(r.step, 7);
  EXPECT_EQ(r.info["curvature_scale"].get<double>(), 0.1234567890123);
  EXPECT_TRUE(sameFloats(r.offset, s.offset));
  EXPECT_TRUE(sameFloats(r.eroded_total, s.eroded_total));
  EXPECT_TRUE(fs::exists(dir / "s/maps/curvature.exr"));
}

TEST_F(Bundle, RewriteReplacesAtomicallyAndLeavesNoTemporaries) {
  ModelBundle m = testing::flatPatch(24);
  writeModelBundle(dir / "m", m);
  m.displacement.data.assign(m.displacement.data.size(), 0.125f);
  writeModelBundle(dir / "m", m);
  EXPECT_FLOAT_EQ(readModelBundle(dir / "m").displacement.data[0], 0.125f);
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename(), "m");
}

TEST_F(Bundle, FailedWriteLeavesNothing) {
  ModelBundle m = testing::flatPatch(24);
  m.base_normal = PlanarImage(10, 10, 3);  // wrong size: an internal error mid-write
  EXPECT_THROW(writeModelBundle(dir / "m", m), Error);
  EXPECT_TRUE(fs::is_empty(dir));
  EXPECT_THROW(writeModelBundle(dir / "missing-parent" / "m", testing::flatPatch(24)), InputError);
}

TEST_F(Bundle, CorruptionIsDetectedAndNamed) {
  writeModelBundle(dir / "m", testing::flatPatch(24));
  {
    std::fstream f(dir / "m/base_normal.exr", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(-5, std::ios::end);
    f.put('\x01');
  }
  try {
    readModelBundle(dir / "m");
    FAIL() << "corruption not detected";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "m/base_normal.exr").string() +
                                         ": checksum mismatch (corrupted or modified "
                                         "bundle)");
  }
}

TEST_F(Bundle, ExrChannelMismatchAndGarbageAreInputErrors) {
  writeExr(dir / "two.exr", PlanarImage(4, 4, 2, 1.0f), {"A", "B"});
  EXPECT_THROW(readExr(dir / "two.exr", 3), InputError);
  std::ofstream(dir / "junk.exr") << "this is not an image";
  EXPECT_THROW(readExr(dir / "junk.exr", 1), InputError);
}

TEST_F(Bundle, ChecksumIsStableAndSensitive) {
  std::ofstream(dir / "a") << "windworn";
  std::ofstream(dir / "b") << "windworm";
  EXPECT_EQ(fileChecksum(dir / "a"), fileChecksum(dir / "a"));
  EXPECT_NE(fileChecksum(dir / "a"), fileChecksum(dir / "b"));
  EXPECT_EQ(fileChecksum(dir / "a").rfind("fnv1a64:", 0), 0u);
}

TEST_F(Bundle, ChecksumIsStandardFnv1a64) {
  // Reference values of the FNV-1a 64 specification's test suite.
  std::ofstream(dir / "empty");
  std::ofstream(dir / "a") << "a";
  std::ofstream(dir / "foobar") << "foobar";
  EXPECT_EQ(fileChecksum(dir / "empty"), "fnv1a64:cbf29ce484222325");
  EXPECT_EQ(fileChecksum(dir / "a"), "fnv1a64:af63dc4c8601ec8c");
  EXPECT_EQ(fileChecksum(dir / "foobar"), "fnv1a64:85944171f73967e8");
  EXPECT_EQ(textChecksum("foobar"), "fnv1a64:85944171f73967e8");
}

TEST_F(Bundle, ThicknessAndErodedThroughRoundTripAndDefaultWhenAbsent) {
  ModelBundle m = testing::flatPatch(24);  // a model without a thickness map: give it one
  m.thickness = PlanarImage(24, 24, 1, 0.5f);
  m.thickness.data[7] = kUnknownThickness;
  writeModelBundle(dir / "m", m);
  const ModelBundle back = readModelBundle(dir / "m");
  EXPECT_EQ(back.thickness.data, m.thickness.data);

  StateData s = someState(24);
  s.eroded_through = PlanarImage(24, 24, 1, 0.0f);
  s.eroded_through.data[30] = 1.0f;
  writeStateBundle(dir / "s", back, s, {});
  const ModelBundle sm = readModelBundle(dir / "s");
  EXPECT_EQ(sm.thickness.data, m.thickness.data);  // copied with the model files
  EXPECT_EQ(readState(dir / "s", sm).eroded_through.data, s.eroded_through.data);

  // Bundles written before the maps existed: unknown thickness, nothing eroded through.
  std::filesystem::remove(dir / "s/thickness.exr");
  std::filesystem::remove(dir / "s/state/eroded_through.exr");
  for (const char* f : {"s/manifest.json", "s/state.json"}) {
    nlohmann::json j = load(dir / f);
    j["checksums"].erase(f[2] == 'm' ? "thickness.exr" : "state/eroded_through.exr");
    saveSealed(dir / f, j);
  }
  const ModelBundle old = readModelBundle(dir / "s");
  for (float t : old.thickness.data) ASSERT_EQ(t, kUnknownThickness);
  const StateData old_state = readState(dir / "s", old);
  ASSERT_EQ(old_state.eroded_through.data.size(), size_t(24 * 24));
  for (float v : old_state.eroded_through.data) ASSERT_EQ(v, 0.0f);
}

}  // namespace
}  // namespace windworn
