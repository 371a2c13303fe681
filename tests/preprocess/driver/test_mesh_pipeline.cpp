// The mesh pipeline on real meshes from the libcgal-demo corpus (WINDWORN_CORPUS_DIR, extracted
// at configure time): a bunny, the armadillo, a genus-1 knot, a genus-2 mesh, fandisk (sharp
// features) and a mesh with holes.
//   Stages: the outer shell is watertight, self-intersection free, outward and strictly encloses
//   the input (every input vertex inside, no input face touching it); the base is the same, adds
//   no height-field violations to the shell's (closest-point samples) and at most 1e-5 of its
//   dense bake rays violate where the shell's do not. Figures per mesh are printed.
//   End to end (preprocessMesh at 1024^2): hausdorff_rel <= 0.005, ray_hit_fraction >= 0.995,
//   heightfield_violations = 0, a valid base, and the export of the un-eroded model round-trips
//   within 0.005 of the diagonal both ways (against the input with its holes filled, as the
//   pipeline fills them, from the export's side).
//   `windworn run` on a scene that names a corpus mesh: preprocess, simulate with a frame per
//   step, turntable and contact sheet, each frame showing the model.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <string>
#include <vector>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include "silhouette.h"
#include "temp_dir.h"
#include "windworn/bundle.h"
#include "windworn/export.h"
#include "windworn/mesh_preprocess.h"
#include "windworn/renderer.h"

#ifndef WINDWORN_CORPUS_DIR
#define WINDWORN_CORPUS_DIR ""
#endif

namespace windworn {
namespace {

namespace fs = std::filesystem;

struct CorpusMesh {
  const char* file;
  const char* what;
};

// Test names and failure messages show the file, not the struct's bytes.
void PrintTo(const CorpusMesh& m, std::ostream* os) {
  *os << m.file;
}

const CorpusMesh kCorpus[] = {
    {"bunny00.off", "bunny, 75k faces"}, {"armadillo.off", "armadillo, 52k faces"},
    {"knot1.off", "genus-1 knot"},       {"eight.off", "genus 2"},
    {"fandisk.off", "sharp features"},   {"elephant-with-holes.off", "holes"},
};

fs::path corpusFile(const char* name) {
  return fs::path(WINDWORN_CORPUS_DIR) / "data" / "meshes" / name;
}

/// Runs `windworn ARGS` with its output in `log`; true when it exits with status 0.
bool runWindworn(const std::string& args, const fs::path& log) {
  return test::runWindworn(args, log) == 0;
}

std::string fmt(double seconds) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", seconds);
  return buf;
}

double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

class Corpus : public ::testing::TestWithParam<CorpusMesh> {
 protected:
  void SetUp() override {
    if (!fs::exists(corpusFile(GetParam().file)))
      GTEST_SKIP() << "corpus mesh " << corpusFile(GetParam().file)
                   << " not found (libcgal-demo not installed?)";
  }
};

std::string caseName(const ::testing::TestParamInfo<CorpusMesh>& info) {
  std::string n = info.param.file;
  n = n.substr(0, n.find('.'));
  for (char& c : n)
    if (!isalnum(static_cast<unsigned char>(c))) c = '_';
  return n;
}

/// Builds the shell and base of corpus mesh `c` with `o` and checks them (the same checks for
/// every simplifier); prints the figures.
void checkShellAndBase(const CorpusMesh& c, MeshPreprocessOptions o) {
  const fs::path file = corpusFile(c.file);
  auto t = std::chrono::steady_clock::now();
  PreprocessReport r;
  TriMesh original = loadMesh(file, &r);
  const double load_s = since(t);
  const double diag = boundingBox(original).diagonal();
  o.progress = false;
  const HoleFillStats fill = fillHoles(original, o.fill_holes_rel * diag);
  EXPECT_EQ(fill.failed, 0u);
  t = std::chrono::steady_clock::now();
  const BaseResult b = buildBase(original, o, file.string(), &r);
  const double base_s = since(t);

  // The shell: alpha_wrap_3's guarantees, checked.
  const ClosedMeshCheck shell = checkClosedMesh(b.shell, original);
  EXPECT_TRUE(shell.watertight);
  EXPECT_FALSE(shell.self_intersects);
  EXPECT_TRUE(shell.outward);
  EXPECT_EQ(shell.points_outside, 0u);
  EXPECT_EQ(shell.surface_intersections, 0u);

  // The base.
  const ClosedMeshCheck base = checkClosedMesh(b.base, original);
  EXPECT_TRUE(base.watertight);
  EXPECT_FALSE(base.self_intersects);
  EXPECT_TRUE(base.outward);
  EXPECT_EQ(base.degenerate_faces, 0u);
  EXPECT_EQ(base.points_outside, 0u);
  EXPECT_EQ(base.surface_intersections, 0u);
  // Height field: no input sample sees the base edge-on (none but those that already see the
  // shell so: slits narrower than the wrap can enter), and no bake ray (cast as the bake casts
  // them, densely) grazes an input face or, on closed inputs, misses or hits a back face where
  // the shell's rays do not.
  const double dir_length = o.direction_smoothing_rel * diag;
  const size_t hf = countHeightfieldViolations(original, b.base, 88.0, dir_length);
  EXPECT_LE(hf, b.shell_heightfield_violations);
  // The dense validation rays (~450k, several per bake texel) may leave a stray grazing ray
  // or so in a thin crevice the retries could not clear (the armadillo keeps one at 0.8
  // degrees); the bake itself must have none (EndToEndAt1024).
  EXPECT_LE(double(b.ray_violations), 1e-5 * double(b.rays.rays));
  EXPECT_LE(b.base.faces.size(), b.shell.faces.size());
  const RayCheck rays =
      castBaseRays(original, b.base, o.outer_rel * diag, 2.0, 4, false, dir_length);

  std::string seconds;
  for (const auto& [name, s] : b.seconds) seconds += " " + name + " " + fmt(s);
  std::printf(
      "%-24s %-9s input %zu faces | shell %zu faces (alpha %.4f) | base %zu faces, %d "
      "attempt(s)%s | %s | hf %zu (shell %zu) | rays %zu: %zu miss %zu back %zu grazing %zu "
      "deep, %zu violating beyond the shell's | load %.2f s%s | total %.2f s\n",
      c.file, o.simplifier.c_str(), original.faces.size(), b.shell.faces.size(), b.alpha / diag,
      b.base.faces.size(), b.attempts, b.used_shell ? " (shell)" : "",
      base.ok() ? "watertight, no self-intersection, encloses" : base.problem().c_str(), hf,
      b.shell_heightfield_violations, rays.rays, rays.misses, rays.back_faces, rays.grazing,
      rays.deep, b.ray_violations, load_s, seconds.c_str(), load_s + base_s);
}

TEST_P(Corpus, ShellAndBaseAreValid) {
  checkShellAndBase(GetParam(), MeshPreprocessOptions{});
}

// The base from OpenMesh's Decimater (the same veto as a Decimater module) meets the same checks.
TEST(CorpusDecimater, ShellAndBaseAreValid) {
  for (const CorpusMesh& c : {kCorpus[2], kCorpus[4]}) {  // knot1, fandisk
    SCOPED_TRACE(c.file);
    if (!fs::exists(corpusFile(c.file))) GTEST_SKIP() << "corpus mesh " << c.file << " not found";
    MeshPreprocessOptions o;
    o.simplifier = "decimater";
    checkShellAndBase(c, o);
  }
}

TEST_P(Corpus, EndToEndAt1024) {
  const fs::path file = corpusFile(GetParam().file);
  MeshPreprocessOptions o;
  o.progress = false;
  PreprocessReport r;
  const auto t = std::chrono::steady_clock::now();
  const ModelBundle m = preprocessMesh(file, o, &r);
  const double total = since(t);
  EXPECT_LE(r.hausdorff_rel, 0.005);
  EXPECT_GE(r.ray_hit_fraction, 0.995);
  EXPECT_EQ(r.heightfield_violations, 0u);
  EXPECT_TRUE(r.base_watertight);
  EXPECT_FALSE(r.base_self_intersects);
  EXPECT_EQ(m.manifest["quality"]["hausdorff_rel"].get<double>(), r.hausdorff_rel);
  EXPECT_TRUE(m.manifest["seconds"].contains("shell"));
  EXPECT_TRUE(m.manifest["seconds"].contains("bake"));

  // Every chart one-to-one: no uv triangle of the base is degenerate or turned against the
  // others (the atlas keeps one orientation for all charts).
  const BaseMesh& bm = m.base_mesh;
  size_t positive = 0, negative = 0;
  for (const auto& tri : bm.uv_indices) {
    const auto &a = bm.uvs[tri[0]], &b = bm.uvs[tri[1]], &c = bm.uvs[tri[2]];
    const double area2 = (double(b[0]) - a[0]) * (double(c[1]) - a[1]) -
                         (double(b[1]) - a[1]) * (double(c[0]) - a[0]);
    positive += area2 > 0;
    negative += area2 < 0;
  }
  EXPECT_EQ(std::min(positive, negative), 0u);
  EXPECT_EQ(positive + negative, bm.uv_indices.size());

  // No needles: no valid texel far deeper than the median of its valid neighbours (a ray that
  // ran through a gap to a far part of the model; the armadillo had 10 such texels 5-75% of
  // the diagonal deep before the bake replaced them with the closest point of their ray).
  size_t needles = 0;
  for (int y = 1; y + 1 < m.height; ++y)
    for (int x = 1; x + 1 < m.width; ++x) {
      const size_t i = size_t(y) * m.width + x;
      if (!m.valid[i]) continue;
      std::vector<float> around;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const size_t j = size_t(y + dy) * m.width + size_t(x + dx);
          if (j != i && m.valid[j]) around.push_back(m.displacement.data[j]);
        }
      if (around.size() < 3) continue;
      std::nth_element(around.begin(), around.begin() + long(around.size() / 2), around.end());
      needles += m.displacement.data[i] > around[around.size() / 2] + 0.05 * r.diagonal;
    }
  EXPECT_LE(needles, 2u);

  // Export of the un-eroded model against the input, both ways: every input point is on the
  // export, and every exported point is on the input or on one of its hole fills (the same
  // fillHoles preprocessMesh applies).
  const SurfaceMesh s = displacedSurface(m);
  const TriMesh original = loadMesh(file);
  TriMesh repaired = original;
  const HoleFillStats fill = fillHoles(repaired, o.fill_holes_rel * r.diagonal);
  EXPECT_EQ(fill.filled, r.holes.filled);
  EXPECT_EQ(fill.open, r.holes.open);
  TriMesh exported;
  exported.positions = s.positions;
  exported.faces = s.faces;
  std::vector<std::array<double, 3>> probes = original.positions;
  for (const auto& f : original.faces) {
    std::array<double, 3> c{0, 0, 0};
    for (uint32_t v : f)
      for (int k = 0; k < 3; ++k) c[size_t(k)] += original.positions[v][size_t(k)] / 3.0;
    probes.push_back(c);
  }
  const double forward = maxDistanceToMesh(s.positions, repaired) / r.diagonal;
  const double backward = maxDistanceToMesh(probes, exported) / r.diagonal;
  EXPECT_LE(forward, 0.005);
  EXPECT_LE(backward, 0.005);

  std::string seconds;
  for (const auto& [name, sec] : r.seconds) seconds += " " + name + " " + fmt(sec);
  std::printf(
      "%-24s 1024^2: base %zu faces, %zu charts | hausdorff_rel %.2e, ray_hit_fraction "
      "%.5f, heightfield_violations %zu, coverage %.3f | holes %zu filled (%.1f%% of the area, "
      "%.1f%% of the texels), %zu open | export %zu vertices, Hausdorff %.2e / %.2e | "
      "needles %zu (despiked %d) | seconds%s (measured %.2f)\n",
      GetParam().file, r.base_faces, r.charts, r.hausdorff_rel, r.ray_hit_fraction,
      r.heightfield_violations, r.atlas_coverage, r.holes.filled, 100 * r.holes.area_fraction,
      100 * r.fill_texel_fraction, r.holes.open, s.positions.size(), forward, backward, needles,
      m.manifest["quality"].value("despiked_texels", -1), seconds.c_str(), total);
}

INSTANTIATE_TEST_SUITE_P(Meshes, Corpus, ::testing::ValuesIn(kCorpus), caseName);

TEST(CorpusRun, SceneNamingAMeshRunsEndToEnd) {
  const fs::path mesh = corpusFile("knot1.off");
  if (!fs::exists(mesh)) GTEST_SKIP() << "corpus mesh " << mesh << " not found";
  const test::TempDir dir("corpus-run");
  const fs::path scene = dir / "knot.toml";
  std::ofstream(scene) << "model = \"" << mesh.string() << "\"\nresolution = 512\n"
                       << "[wind]\nfrom = [-1.0, 0.5, 0.0]\n[simulation]\nsteps = 3\n"
                       << "[mesh]\nbase_faces = 3000\n";
  const fs::path out = dir / "out";
  const std::string args = "run " + scene.string() + " -o " + out.string();
  ASSERT_TRUE(runWindworn(args, dir / "log.txt")) << args;

  // The model was preprocessed from the mesh, and the state holds the 3 steps.
  const ModelBundle model = readModelBundle(out / "model");
  EXPECT_EQ(model.width, 512);
  EXPECT_NE(model.manifest["source"].get<std::string>().find("knot1.off"), std::string::npos);
  // The scene's [mesh] settings reached the pipeline.
  EXPECT_EQ(model.manifest["preprocess"]["mesh"]["base_faces"].get<int>(), 3000);
  EXPECT_LE(model.manifest["base_faces"].get<int>(), 3000);
  ASSERT_TRUE(isStateBundle(out / "state"));
  const StateData state = readState(out / "state", model);
  EXPECT_EQ(state.step, 3);
  double eroded = 0;
  for (float e : state.eroded_total.data) eroded = std::max(eroded, double(e));
  EXPECT_GT(eroded, 0.0);
  EXPECT_TRUE(fs::exists(out / "profile.json"));

  // Frames: every step, the turntable and the contact sheet, each with the model in view (not
  // uniform: a real spread of pixel values).
  std::vector<fs::path> frames = {out / "step.0001.png", out / "step.0003.png",
                                  out / "turntable.0001.png", out / "turntable.0036.png",
                                  out / "contact_sheet.png"};
  for (const fs::path& f : frames) {
    ASSERT_TRUE(fs::exists(f)) << f;
    OIIO::ImageBuf img(f.string());
    ASSERT_TRUE(img.read()) << f;
    const auto stats = OIIO::ImageBufAlgo::computePixelStats(img);
    double spread = 0;
    for (float v : stats.stddev) spread = std::max(spread, double(v));
    EXPECT_GT(spread, 0.05) << f << " is nearly uniform";
  }
  EXPECT_FALSE(fs::exists(out / "step.0004.png"));
}

// Relief against mesh mode on a mesh whose rays enter the shell three or four times (the knot's
// tubes pass behind each other): a ray that misses the nearest tube near its silhouette must go
// on to the tube behind it, not only to the farthest one. Before the grid walk, these views had
// 13 and 26 pixels of background inside the mesh frame's silhouette.
TEST(CorpusRun, ReliefFindsTheMiddleLayers) {
  const fs::path mesh = corpusFile("knot1.off");
  if (!fs::exists(mesh)) GTEST_SKIP() << "corpus mesh " << mesh << " not found";
  const test::TempDir dir("corpus-layers");
  auto run = [&](const std::string& args) { return runWindworn(args, dir / "log.txt"); };
  ASSERT_TRUE(run("preprocess " + mesh.string() + " -o " + (dir / "model").string() +
                  " --resolution 512 --base-faces 3000"));
  for (const char* azimuth : {"110", "270"}) {
    SCOPED_TRACE(azimuth);
    std::vector<uint8_t> alpha[2];
    for (int mode = 0; mode < 2; ++mode) {
      const fs::path out = dir / (std::string(mode ? "mesh_" : "relief_") + azimuth);
      ASSERT_TRUE(run("render " + (dir / "model").string() + " -o " + out.string() +
                      " --background transparent --camera azimuth=" + azimuth +
                      (mode ? " --mode mesh" : "")));
      OIIO::ImageBuf img((out / "step.0000.png").string());
      ASSERT_TRUE(img.read(0, 0, true, OIIO::TypeDesc::UINT8));
      ASSERT_EQ(img.nchannels(), 4);
      const int w = img.spec().width, h = img.spec().height;
      std::vector<uint8_t> px(size_t(w) * h * 4);
      ASSERT_TRUE(
          img.get_pixels(OIIO::ROI(0, w, 0, h, 0, 1, 0, 4), OIIO::TypeDesc::UINT8, px.data()));
      for (size_t i = 0; i < size_t(w) * h; ++i) alpha[mode].push_back(px[4 * i + 3]);
    }
    const int w = 800, h = 800;
    ASSERT_EQ(alpha[0].size(), size_t(w) * h);
    const int holes = testing::holesInsideSilhouette(alpha[1], alpha[0], w, h);
    const double iou = maskIoU(alpha[0], alpha[1]);
    std::printf("knot, azimuth %s: %d holes, IoU %.4f\n", azimuth, holes, iou);
    EXPECT_LE(holes, 3);
    EXPECT_GE(iou, 0.99);
  }
}

}  // namespace
}  // namespace windworn
