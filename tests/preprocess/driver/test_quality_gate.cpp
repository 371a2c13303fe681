// The checks of `windworn preprocess MESH` around the pipeline, on small meshes written here:
//   quality bars: a missed bar without --accept-quality exits 2 with one line naming the file,
//   the bar and by how much, and writes nothing; with --accept-quality the bundle is written
//   and its manifest says quality_targets_met: false (true when the bars are met); the
//   threshold flags reach the check (and the manifest); retries are recorded per attempt and
//   stop at --quality-retries and the --quality-budget;
//   checks before work: an output whose parent is missing or a file, an output that is a file
//   or a non-empty directory that is not a model bundle, all fail before the mesh is even read
//   (the mesh given is garbage, whose error would come first otherwise);
//   coordinates float32 cannot hold the shape in (near 1e38, or far from the origin for their
//   extent): a clear error;
//   qualityMisses and checkFloatRange as functions.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_test_util.h"
#include "mesh/mesh_topology.h"
#include "test_meshes.h"
#include "windworn/error.h"
#include "windworn/mesh_preprocess.h"

namespace windworn {
namespace {
namespace fs = std::filesystem;

/// An OFF file of `mesh` with every coordinate scaled by `scale` and moved by `shift`.
fs::path writeOff(const fs::path& file, const TriMesh& mesh, double scale = 1, double shift = 0) {
  std::ofstream out(file);
  out << "OFF\n" << mesh.positions.size() << " " << mesh.faces.size() << " 0\n";
  out.precision(17);
  for (const auto& p : mesh.positions)
    out << p[0] * scale + shift << " " << p[1] * scale + shift << " " << p[2] * scale + shift
        << "\n";
  for (const auto& f : mesh.faces) out << "3 " << f[0] << " " << f[1] << " " << f[2] << "\n";
  return file;
}

nlohmann::json readManifest(const fs::path& bundle) {
  nlohmann::json j;
  std::ifstream(bundle / "manifest.json") >> j;
  return j;
}

class QualityGate : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp = std::make_unique<test::TempDir>("quality-gate");
    dir = tmp->path();
    sphere = writeOff(dir / "sphere.off", testing::icosphere(3, 1.0));
  }
  static void TearDownTestSuite() { tmp.reset(); }
  static test::CliResult run(const std::string& args) { return test::runCommand(dir, args); }
  static std::string pre(const fs::path& mesh, const fs::path& out, const std::string& flags) {
    // A coarse wrap (the sphere needs no finer one) keeps each run to a second or two.
    return fmt::format(
        "preprocess {} -o {} --resolution 128 --base-faces 400 --alpha 0.04 --offset 0.004 -q {}",
        mesh.string(), out.string(), flags);
  }
  inline static std::unique_ptr<test::TempDir> tmp;
  inline static fs::path dir, sphere;
};

TEST_F(QualityGate, MetBarsWriteTheBundleMarkedMet) {
  const fs::path out = dir / "met";
  const test::CliResult r = run(pre(sphere, out, ""));
  ASSERT_EQ(r.code, 0) << r.log;
  const nlohmann::json m = readManifest(out);
  EXPECT_TRUE(m["quality_targets_met"].get<bool>());
  EXPECT_FALSE(m.contains("quality_missed"));
  EXPECT_LE(m["quality"]["hausdorff_rel"].get<double>(), 0.005);
  EXPECT_EQ(m["preprocess"]["attempts"].size(), 1u);
  EXPECT_EQ(m["quality_targets"]["max_hausdorff"].get<double>(), 0.005);
}

TEST_F(QualityGate, RimTexelsOfAnOpenSheetCountAsHits) {
  // A bowl (the sphere less its top cap; the opening is too large to fill): the shell wraps
  // around the bowl's rim, so the rays of a band of texels there pass beside the sheet's edge.
  // Their value, the closest point, lies on that edge: they count as hits and are reported.
  TriMesh bowl = testing::icosphere(3, 1.0);
  std::vector<std::array<uint32_t, 3>> kept;
  for (const auto& f : bowl.faces)
    if (bowl.positions[f[0]][2] + bowl.positions[f[1]][2] + bowl.positions[f[2]][2] < 1.5)
      kept.push_back(f);
  bowl.faces = kept;
  const fs::path file = writeOff(dir / "bowl.off", bowl), out = dir / "bowl";
  const test::CliResult r = run(pre(file, out, "--accept-quality"));
  ASSERT_EQ(r.code, 0) << r.log;
  const nlohmann::json q = readManifest(out)["quality"];
  EXPECT_FALSE(q["original_closed"].get<bool>());
  EXPECT_GT(q["rim_texels"].get<size_t>(), 0u);
  EXPECT_GE(q["ray_hit_fraction"].get<double>(), 0.995);
  // The rim texels' surface is on the input (the displaced-to-original distance covers them).
  EXPECT_LE(q["hausdorff_displaced_to_original_rel"].get<double>(), 1e-3);

  const fs::path closed = dir / "closed";
  ASSERT_EQ(run(pre(sphere, closed, "")).code, 0);
  EXPECT_EQ(readManifest(closed)["quality"]["rim_texels"].get<size_t>(), 0u);
}

/// The icosphere with one vertex moved across the far edge of one of its faces and lifted: that
/// face now lies folded over its neighbour across the edge, turned over, higher than it.
/// `folded` is that face.
TriMesh sphereWithAFoldedFace(size_t* folded) {
  TriMesh m = testing::icosphere(3, 1.0);
  const auto f = m.faces[100];
  const auto& a = m.positions[f[1]];
  const auto& b = m.positions[f[2]];
  auto& v = m.positions[f[0]];
  std::array<double, 3> w{};
  for (int k = 0; k < 3; ++k) w[size_t(k)] = a[size_t(k)] + b[size_t(k)] - v[size_t(k)];
  const double r = std::hypot(w[0], w[1], w[2]);
  for (int k = 0; k < 3; ++k) v[size_t(k)] = 1.01 * w[size_t(k)] / r;
  *folded = 100;
  return m;
}

TEST_F(QualityGate, TurnedOverFacesAreSeenFromBehindWithoutAViolation) {
  size_t folded = 0;
  const TriMesh m = sphereWithAFoldedFace(&folded);
  const std::vector<uint8_t> turned = detail::turnedOverFaces(m);
  EXPECT_TRUE(turned[folded]);
  EXPECT_LE(std::count(turned.begin(), turned.end(), 1), 2);
  const std::vector<uint8_t> none = detail::turnedOverFaces(testing::icosphere(3, 1.0));
  EXPECT_EQ(std::count(none.begin(), none.end(), 1), 0);

  // The radial ray over the folded face's centre meets its back before anything else: the
  // case the bake would count as a height-field violation were the face one-sided.
  const auto& f = m.faces[folded];
  glm::dvec3 c{};
  for (uint32_t v : f) c += toDvec3(m.positions[v]) / 3.0;
  const glm::dvec3 origin = 2.0 * c, ray = -glm::normalize(c);
  double best = 1e30;
  size_t first = 0;
  for (size_t g = 0; g < m.faces.size(); ++g) {
    const glm::dvec3 p0 = toDvec3(m.positions[m.faces[g][0]]),
                     e1 = toDvec3(m.positions[m.faces[g][1]]) - p0,
                     e2 = toDvec3(m.positions[m.faces[g][2]]) - p0;
    const glm::dvec3 h = glm::cross(ray, e2), s = origin - p0, q = glm::cross(s, e1);
    const double det = glm::dot(e1, h), u = glm::dot(s, h) / det, w = glm::dot(ray, q) / det;
    const double t = glm::dot(e2, q) / det;
    if (u >= 0 && w >= 0 && u + w <= 1 && t > 0 && t < best) {
      best = t;
      first = g;
    }
  }
  ASSERT_EQ(first, folded);
  EXPECT_GT(glm::dot(detail::faceCross(m, folded), ray), 0);  // its back faces the ray

  const fs::path file = writeOff(dir / "folded.off", m), out = dir / "folded";
  const test::CliResult r = run(pre(file, out, "--accept-quality"));
  ASSERT_EQ(r.code, 0) << r.log;
  const nlohmann::json q = readManifest(out)["quality"];
  EXPECT_GE(q["turned_over_faces"].get<size_t>(), 1u);
  EXPECT_EQ(q["heightfield_violations"].get<size_t>(), 0u);
  EXPECT_EQ(q["misses"]["back_face"].get<size_t>(), 0u);
  EXPECT_GE(q["ray_hit_fraction"].get<double>(), 0.995);
  const fs::path plain = dir / "unfolded";
  ASSERT_EQ(run(pre(sphere, plain, "")).code, 0);
  EXPECT_EQ(readManifest(plain)["quality"]["turned_over_faces"].get<size_t>(), 0u);
}

TEST_F(QualityGate, MissedBarExitsTwoWithOneLineAndWritesNothing) {
  const fs::path out = dir / "missed";
  const test::CliResult r = run(pre(sphere, out, "--max-hausdorff 1e-6 --quality-retries 0"));
  test::expectInputError(r, sphere.string() + ": quality bars missed after 1 attempt");
  EXPECT_NE(r.log.find("hausdorff_rel"), std::string::npos) << r.log;
  EXPECT_NE(r.log.find("> 1e-06"), std::string::npos) << r.log;
  EXPECT_NE(r.log.find("--accept-quality"), std::string::npos) << r.log;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(test::leftovers(dir));
}

TEST_F(QualityGate, AcceptQualityWritesTheBundleMarkedMissed) {
  const fs::path out = dir / "accepted";
  const test::CliResult r =
      run(pre(sphere, out, "--max-hausdorff 1e-6 --quality-retries 1 --accept-quality"));
  ASSERT_EQ(r.code, 0) << r.log;
  const nlohmann::json m = readManifest(out);
  EXPECT_FALSE(m["quality_targets_met"].get<bool>());
  ASSERT_EQ(m["quality_missed"].size(), 1u);
  EXPECT_NE(m["quality_missed"][0].get<std::string>().find("hausdorff_rel"), std::string::npos);
  EXPECT_EQ(m["quality_targets"]["max_hausdorff"].get<double>(), 1e-6);
  EXPECT_TRUE(m["preprocess"]["mesh"]["accept_quality"].get<bool>());
  // One retry, with a finer wrap (what a missed hausdorff bar points at).
  const nlohmann::json& attempts = m["preprocess"]["attempts"];
  ASSERT_EQ(attempts.size(), 2u);
  EXPECT_LT(attempts[1]["alpha_rel"].get<double>(), attempts[0]["alpha_rel"].get<double>());
  EXPECT_FALSE(attempts[0]["bars_met"].get<bool>());
}

TEST_F(QualityGate, ThresholdFlagsAreHonoured) {
  // Out-of-range bars are refused; loose bars reach the check and the manifest.
  test::expectInputError(run(pre(sphere, dir / "x", "--min-hit-fraction 1.5")), "min_hit_fraction");
  test::expectInputError(run(pre(sphere, dir / "x", "--max-hausdorff 0")), "max_hausdorff");
  test::expectInputError(run(pre(sphere, dir / "x", "--max-violations -1")), "max_violations");
  const fs::path out = dir / "loose";
  const test::CliResult r =
      run(pre(sphere, out, "--max-hausdorff 0.5 --min-hit-fraction 0.5 --max-violations 7"));
  ASSERT_EQ(r.code, 0) << r.log;
  const nlohmann::json m = readManifest(out);
  EXPECT_TRUE(m["quality_targets_met"].get<bool>());
  EXPECT_EQ(m["quality_targets"]["max_hausdorff"].get<double>(), 0.5);
  EXPECT_EQ(m["quality_targets"]["min_hit_fraction"].get<double>(), 0.5);
  EXPECT_EQ(m["quality_targets"]["max_violations"].get<int>(), 7);
}

TEST_F(QualityGate, RetriesStopAtTheBudget) {
  // A budget shorter than the first attempt: no retry, however many are allowed.
  const fs::path out = dir / "budget";
  const test::CliResult r =
      run(pre(sphere, out,
              "--max-hausdorff 1e-6 --quality-retries 5 --quality-budget 0.01 --accept-quality"));
  ASSERT_EQ(r.code, 0) << r.log;
  EXPECT_EQ(readManifest(out)["preprocess"]["attempts"].size(), 1u);
}

TEST_F(QualityGate, OutputIsCheckedBeforeTheWork) {
  // A file that is not a mesh: were the output checked after reading it (or after the work),
  // the error would be about the mesh.
  const fs::path garbage = test::writeText(dir / "garbage.off", "OFF\n4000 1 0\n0 0 0\n");
  const fs::path file = test::writeText(dir / "a-file", "not a bundle\n");
  const fs::path full = dir / "full";
  fs::create_directories(full);
  test::writeText(full / "notes.txt", "mine\n");
  const struct {
    fs::path out;
    std::string problem;
  } cases[] = {
      {dir / "no" / "such" / "dir" / "m", "output directory's parent does not exist"},
      {file / "m", "output directory's parent does not exist"},
      {file, "exists and is not a bundle directory"},
      {full, "exists and is not a model bundle"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.out.string());
    const test::CliResult r =
        run(fmt::format("preprocess {} -o {} -q", garbage.string(), c.out.string()));
    test::expectInputError(r, c.out.string() + ": " + c.problem);
  }
  EXPECT_TRUE(fs::exists(full / "notes.txt"));
  EXPECT_EQ(test::readText(file), "not a bundle\n");
  if (::geteuid() != 0) {  // root writes anywhere
    const fs::path locked = dir / "locked";
    fs::create_directories(locked);
    fs::permissions(locked, fs::perms::owner_read | fs::perms::owner_exec);
    test::expectInputError(
        run(fmt::format("preprocess {} -o {} -q", garbage.string(), (locked / "m").string())),
        "is not writable");
    fs::permissions(locked, fs::perms::owner_all);
  }
}

TEST_F(QualityGate, CoordinatesFloat32CannotHoldAreAClearError) {
  const TriMesh s = testing::icosphere(1, 1.0);
  const fs::path huge = writeOff(dir / "huge.off", s, 1e38);
  test::expectInputError(run(pre(huge, dir / "x", "")),
                         huge.string() + ": coordinates up to 1e+38: float32");
  const fs::path far = writeOff(dir / "far.off", s, 1.0, 1e5);
  test::expectInputError(run(pre(far, dir / "x", "")), far.string() + ": coordinates up to");
  const fs::path tiny = writeOff(dir / "tiny.off", s, 1e-25);
  test::expectInputError(run(pre(tiny, dir / "x", "")), "too small for float32");
  EXPECT_FALSE(fs::exists(dir / "x"));
  // The same shape near the origin at a large but representable scale is fine.
  const fs::path large = writeOff(dir / "large.off", testing::icosphere(3, 1.0), 1e12);
  const test::CliResult ok = run(pre(large, dir / "large", ""));
  EXPECT_EQ(ok.code, 0) << ok.log;
}

TEST(QualityChecks, MissesNameTheBarsAndCheckFloatRangeTheScale) {
  MeshPreprocessOptions o;
  PreprocessReport r;
  r.hausdorff_rel = 0.004;
  r.ray_hit_fraction = 0.999;
  r.heightfield_violations = 0;
  r.base_watertight = true;
  r.base_self_intersects = false;
  EXPECT_TRUE(qualityMisses(r, o).empty());
  r.hausdorff_rel = 0.01;
  r.heightfield_violations = 3;
  const std::vector<QualityMiss> m = qualityMisses(r, o);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].bar, "hausdorff_rel");
  EXPECT_EQ(m[0].describe(), "hausdorff_rel 0.01 > 0.005 (2.0x the bar)");
  EXPECT_EQ(m[1].describe(), "heightfield_violations 3 > 0");
  o.max_violations = 3;
  EXPECT_EQ(qualityMisses(r, o).size(), 1u);
  r.ray_hit_fraction = 0.99;
  EXPECT_EQ(qualityMisses(r, o).back().bar, "ray_hit_fraction");

  Bbox b;
  b.min = {-1, -1, -1};
  b.max = {1, 1, 1};
  EXPECT_NO_THROW(checkFloatRange(b, "ok"));
  b.min = {1e3, 1e3, 1e3};  // spacing ~1.2e-4 over a diagonal ~1.7e3: fine
  b.max = {2e3, 2e3, 2e3};
  EXPECT_NO_THROW(checkFloatRange(b, "ok"));
  b.min = {1e4, 0, 0};  // spacing ~1e-3 over a diagonal of 1.7: not
  b.max = {1e4 + 1, 1, 1};
  EXPECT_THROW(checkFloatRange(b, "far"), InputError);
  b.min = {-3e38, 0, 0};
  b.max = {3e38, 1, 1};
  EXPECT_THROW(checkFloatRange(b, "huge"), InputError);
}

}  // namespace
}  // namespace windworn
