// Golden images of the three seed scenes (torus, cggm-cylinder, relief-cylinder), small, compared
// with OpenImageIO's ImageBufAlgo::compare (as idiff does) under a tolerance per test. On failure
// the frame and a diff image (|difference| x 8) are written under the build tree. The references
// in tests/render/golden/ are regenerated only with WINDWORN_GEN_REFERENCE=1. Never exact
// equality: llvmpipe versions differ in the last bits of filtering and rasterization.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include "render_test_util.h"

namespace windworn {
namespace {

namespace fs = std::filesystem;
using namespace OIIO;

struct GoldenScene {
  const char* name;
  const char* shape;
  std::array<double, 3> wind;
  const char* camera;
  // Tolerance: a pixel fails when a channel differs by more than fail_threshold (of 1); the test
  // fails when more than max_fail_fraction of the pixels fail or the mean error exceeds
  // max_mean_error.
  float fail_threshold = 0.1f;
  double max_fail_fraction = 0.005;
  double max_mean_error = 0.004;
};

ImageBuf toImageBuf(const RenderResult& f) {
  ImageBuf buf(ImageSpec(f.width, f.height, 4, TypeDesc::UINT8));
  buf.set_pixels(ROI(0, f.width, 0, f.height, 0, 1, 0, 4), TypeDesc::UINT8, f.rgba.data());
  return buf;
}

void checkGolden(const GoldenScene& scene) {
  const ModelBundle& model = testing::builtinModel(scene.shape, 256);
  RenderOptions o;
  o.width = o.height = 200;
  Renderer renderer(o);
  renderer.setModel(model);
  renderer.setDisplacement(syntheticErosion(model, scene.wind));
  const RenderResult frame = renderer.render(parseCamera(scene.camera, "golden"), scene.wind);

  const fs::path golden = fs::path(WINDWORN_RENDER_GOLDEN_DIR) / (std::string(scene.name) + ".png");
  const char* gen = std::getenv("WINDWORN_GEN_REFERENCE");
  if (gen && std::string(gen) == "1") {
    fs::create_directories(golden.parent_path());
    writeFrame(golden, frame, FrameFormat::kPng);
    GTEST_SKIP() << "regenerated " << golden;
  }
  ASSERT_TRUE(fs::exists(golden)) << golden << " missing: run with WINDWORN_GEN_REFERENCE=1";
  ImageBuf reference(golden.string());
  ASSERT_TRUE(reference.read(0, 0, true, TypeDesc::UINT8)) << reference.geterror();
  ASSERT_EQ(reference.spec().width, frame.width);
  ASSERT_EQ(reference.spec().height, frame.height);
  // Frames on an opaque background are written as RGB: compare the channels the golden has.
  ImageBuf result = toImageBuf(frame);
  if (reference.nchannels() == 3) result = ImageBufAlgo::channels(result, 3, {0, 1, 2});
  const ImageBufAlgo::CompareResults cmp =
      ImageBufAlgo::compare(result, reference, scene.fail_threshold, scene.fail_threshold / 4);
  // OIIO 2.4 also sets `error` when any pixel is over fail_threshold; the sizes were checked
  // above, so only an error without failing pixels is a failure of the comparison itself.
  ASSERT_FALSE(cmp.error && cmp.nfail == 0) << result.geterror() << reference.geterror();
  const double fail_fraction = double(cmp.nfail) / double(frame.width * frame.height);
  std::printf("%s: mean %.5f, max %.3f, %zu pixels over %.2f (%.3f%%)\n", scene.name, cmp.meanerror,
              cmp.maxerror, size_t(cmp.nfail), double(scene.fail_threshold), 100.0 * fail_fraction);
  const bool ok = fail_fraction <= scene.max_fail_fraction && cmp.meanerror <= scene.max_mean_error;
  if (!ok) {
    const fs::path out = testing::outputDir();
    testing::dumpFrame(frame, std::string("golden_") + scene.name);
    ImageBuf diff = ImageBufAlgo::absdiff(result, reference);
    diff = ImageBufAlgo::channels(diff, 4, {0, 1, 2, -1}, {0.0f, 0.0f, 0.0f, 1.0f});
    diff = ImageBufAlgo::mul(diff, {8.0f, 8.0f, 8.0f, 1.0f});
    diff.write((out / (std::string("golden_") + scene.name + "_diff.png")).string());
  }
  EXPECT_LE(fail_fraction, scene.max_fail_fraction)
      << "see " << (testing::outputDir() / (std::string("golden_") + scene.name + "_diff.png"));
  EXPECT_LE(cmp.meanerror, scene.max_mean_error);
}

TEST(Golden, Torus) {
  checkGolden({"torus", "torus", {-1, 0, 0}, "azimuth=0"});
}

// Seed fig. 4.2: the wind from the upper right, the harder CGGM letters left standing.
TEST(Golden, CggmCylinder) {
  checkGolden({"cggm_cylinder", "cggm-cylinder", {1, 0.8, 0.6}, "azimuth=0"});
}

// Seed fig. 4.3: the wind from above.
TEST(Golden, ReliefCylinder) {
  checkGolden({"relief_cylinder", "relief-cylinder", {0, 1, 0}, "azimuth=20,elevation=25"});
}

}  // namespace
}  // namespace windworn
