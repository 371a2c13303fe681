// A fast sample of the libcgal-demo corpus (WINDWORN_CORPUS_DIR, extracted at configure time)
// through `windworn preprocess` at 256^2 (512^2 where noted), one input of each kind the corpus
// holds: several components, open sheets and open boxes, holes, self-intersections, colours, and
// the inputs with no surface to wrap. Each either meets the quality bars (exit 0, manifest
// quality_targets_met and its metrics within the bars) or gives its clear error (exit 2, one
// line naming the file and the problem, no output written).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_test_util.h"

#ifndef WINDWORN_CORPUS_DIR
#define WINDWORN_CORPUS_DIR ""
#endif

namespace windworn {
namespace {
namespace fs = std::filesystem;

struct SampleMesh {
  const char* file;
  const char* what;
  const char* error;     // nullptr: meets the bars; else a part of its one-line error
  int resolution = 256;  // atlas size
  // A manifest figure (JSON pointer) that must be positive: the repair this input exercises.
  const char* exercised = nullptr;
};

void PrintTo(const SampleMesh& m, std::ostream* os) {
  *os << m.file;
}

const SampleMesh kSample[] = {
    {"ALSTOM_TEST4.off", "six components", nullptr},
    {"cube4-shuffled.off", "a cube with shuffled face orientations", nullptr},
    // The hole's rim is a sharp open edge: at 256^2 a texel spans 0.01 of the diagonal, twice the
    // Hausdorff bar, and the bar is met or missed by 10 % depending on where the texels fall
    // (a finer wrap does not help); at 512^2 it is met with room (2.4e-3, one attempt).
    {"hole.off", "a hole", nullptr, 512},
    {"cactus.off", "per-vertex colours (COFF)", nullptr},
    // Flat walls beside sharp edges: a few texels' rays run within 2 degrees of a wall, and the
    // bake turns those base directions off the wall (at 256^2 no texel falls in that band).
    {"3torus.off", "a sharp-edged genus-3 solid", nullptr, 512, "/quality/direction_repair/rounds"},
    // A decimated scan with faces folded back over their neighbours (seen from behind).
    {"elk.off", "faces turned over (a self-intersecting scan)", nullptr, 512,
     "/quality/turned_over_faces"},
    // The inner part of the triangle lies inside the tetrahedron: no ray from outside sees it,
    // so the Hausdorff bar cannot be met (a finer wrap does not change it: one retry), and the
    // error says so instead of sending the user to a smaller alpha.
    {"tetra_intersected_by_triangle.off", "self-intersecting: a tetrahedron crossed by a triangle",
     "a finer wrap lowered hausdorff_rel by less than 10%"},
    // Sharp corners: at 256^2 a texel spans more than the Hausdorff bar, and a finer wrap does
    // not help (one retry).
    {"cube-ouvert.off", "an open box", "a larger --resolution (a texel spans"},
    {"mesh_with_colors.off", "per-vertex colours on a planar sheet", "one plane"},
    {"triangle.off", "a single triangle", "cannot enclose a volume"},
    {"quad.off", "a single planar quad", "cannot enclose a volume"},
};

fs::path corpusFile(const char* name) {
  return fs::path(WINDWORN_CORPUS_DIR) / "data" / "meshes" / name;
}

std::string caseName(const ::testing::TestParamInfo<SampleMesh>& info) {
  std::string n = info.param.file;
  n = n.substr(0, n.find('.'));
  for (char& c : n)
    if (!isalnum(static_cast<unsigned char>(c))) c = '_';
  return n;
}

class CorpusSample : public ::testing::TestWithParam<SampleMesh> {};

TEST_P(CorpusSample, MeetsTheBarsOrGivesItsClearError) {
  const fs::path file = corpusFile(GetParam().file);
  if (!fs::exists(file)) GTEST_SKIP() << file << " not found (libcgal-demo not installed?)";
  const test::TempDir dir("corpus-sample");
  const fs::path out = dir / "model";
  const test::CliResult r =
      test::runCommand(dir, "preprocess " + file.string() + " -o " + out.string() +
                                " --resolution " + std::to_string(GetParam().resolution) + " -q");
  if (GetParam().error) {
    test::expectInputError(r, file.string() + ": ");
    EXPECT_NE(r.log.find(GetParam().error), std::string::npos) << r.log;
    EXPECT_FALSE(fs::exists(out));
    EXPECT_FALSE(test::leftovers(dir));
    return;
  }
  ASSERT_EQ(r.code, 0) << r.log;
  nlohmann::json m;
  std::ifstream(out / "manifest.json") >> m;
  EXPECT_TRUE(m["quality_targets_met"].get<bool>());
  const nlohmann::json& q = m["quality"];
  EXPECT_LE(q["hausdorff_rel"].get<double>(), 0.005);
  EXPECT_GE(q["ray_hit_fraction"].get<double>(), 0.995);
  EXPECT_EQ(q["heightfield_violations"].get<int>(), 0);
  if (GetParam().exercised) {
    EXPECT_GT(m.at(nlohmann::json::json_pointer(GetParam().exercised)).get<double>(), 0)
        << GetParam().exercised;
  }
  std::printf("%-36s %-55s hausdorff_rel %.2e, ray_hit_fraction %.5f, %zu attempt(s)\n",
              GetParam().file, GetParam().what, q["hausdorff_rel"].get<double>(),
              q["ray_hit_fraction"].get<double>(), m["preprocess"]["attempts"].size());
}

INSTANTIATE_TEST_SUITE_P(Meshes, CorpusSample, ::testing::ValuesIn(kSample), caseName);

}  // namespace
}  // namespace windworn
