// The renderer: relief mode against the tessellated reference (PSNR, silhouette IoU) at the
// default and at grazing views, frames never blank, erosion visible where the wind hits and much
// less on the lee side, the EGL backend, options and camera parsing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "render_test_util.h"
#include "silhouette.h"
#include "windworn/error.h"

namespace windworn {
namespace {

using testing::builtinModel;
using testing::dumpFrame;

const std::array<double, 3> kWindFromLeft = {-1, 0, 0};

/// Relief and mesh frames of one model/displacement/camera, with their PSNR and mask IoU.
struct Comparison {
  RenderResult relief, mesh;
  double psnr = 0, iou = 0;
};

Comparison compareModes(const ModelBundle& model, const PlanarImage& d, const Camera& camera,
                        const std::string& name, int size = 800) {
  RenderOptions o;
  o.width = o.height = size;
  Renderer r(o);
  r.setModel(model);
  r.setDisplacement(d);
  Comparison c;
  c.relief = r.render(camera, kWindFromLeft);
  o.mode = RenderMode::kMesh;
  r.setOptions(o);
  c.mesh = r.render(camera, kWindFromLeft);
  c.psnr = psnrRgb(c.relief.rgba, c.mesh.rgba);
  c.iou = maskIoU(c.relief.coverage, c.mesh.coverage);
  dumpFrame(c.relief, name + "_relief");
  dumpFrame(c.mesh, name + "_mesh");
  std::printf("%s: PSNR %.2f dB, IoU %.4f, relief %.1f ms, mesh %.1f ms\n", name.c_str(), c.psnr,
              c.iou, c.relief.render_ms, c.mesh.render_ms);
  return c;
}

// The eroded torus (a realistic erosion: deeper where the surface faces the wind from -x).
TEST(ReliefVsMesh, ErodedTorusDefaultView) {
  const ModelBundle& model = builtinModel("torus", 512);
  const Comparison c =
      compareModes(model, syntheticErosion(model, kWindFromLeft), Camera{}, "torus_default");
  EXPECT_GE(c.psnr, 30.0);
  EXPECT_GE(c.iou, 0.97);
}

// Texels eroded through are holes in both modes: the torus cut through at one side (every texel
// whose base point has x > 0.9) shows the background there, in relief mode and in mesh mode, and
// the two agree on where.
TEST(ReliefVsMesh, ErodedThroughTexelsAreHolesInBothModes) {
  const ModelBundle& model = builtinModel("torus", 512);
  const PlanarImage d = syntheticErosion(model, kWindFromLeft);
  PlanarImage holes(model.width, model.height, 1, 0.0f);
  for (size_t i = 0; i < holes.data.size(); ++i)
    if (model.base_position.plane(0)[i] > 0.9f) holes.data[i] = 1.0f;
  RenderOptions o;
  o.width = o.height = 400;
  o.wind_marker = false;
  Renderer r(o);
  r.setModel(model);
  auto covered = [](const RenderResult& f) {
    return size_t(
        std::count_if(f.coverage.begin(), f.coverage.end(), [](uint8_t c) { return c > 127; }));
  };
  RenderResult whole[2], cut[2];
  for (int mode = 0; mode < 2; ++mode) {
    o.mode = mode == 0 ? RenderMode::kRelief : RenderMode::kMesh;
    r.setOptions(o);
    r.setDisplacement(d);
    whole[mode] = r.render(Camera{}, kWindFromLeft);
    r.setDisplacement(d, nullptr, nullptr, &holes);
    cut[mode] = r.render(Camera{}, kWindFromLeft);
    dumpFrame(cut[mode], mode == 0 ? "holes_relief" : "holes_mesh");
    // The slice x > 0.9 is about a tenth of the ring seen from the default view.
    EXPECT_LT(double(covered(cut[mode])), 0.97 * double(covered(whole[mode]))) << "mode " << mode;
    EXPECT_GT(double(covered(cut[mode])), 0.6 * double(covered(whole[mode]))) << "mode " << mode;
  }
  EXPECT_GE(maskIoU(cut[0].coverage, cut[1].coverage), 0.95);
}

// Grazing: the ring seen almost edge-on, so most rays cross the shell layer at a shallow angle
// and the silhouette is the displaced surface's.
TEST(ReliefVsMesh, ErodedTorusGrazingView) {
  const ModelBundle& model = builtinModel("torus", 512);
  const PlanarImage d = syntheticErosion(model, kWindFromLeft);
  for (const char* view : {"azimuth=0,elevation=80", "azimuth=35,elevation=8,distance=1.2"}) {
    SCOPED_TRACE(view);
    const Comparison c =
        compareModes(model, d, parseCamera(view, "test"),
                     std::string("torus_grazing_") + (view[8] == '0' ? "top" : "side"));
    EXPECT_GE(c.psnr, 30.0);
    EXPECT_GE(c.iou, 0.97);
  }
}

// Turntable views that look along the inside of the ring: rays near the inner silhouette run
// along the concave inner equator, crossing edges back and forth for many rounds of the march;
// a march that gives up early leaves a hole there (it did: 70-85 pixels at 800x800).
TEST(ReliefVsMesh, NoHolesAlongTheInnerRim) {
  const ModelBundle& model = builtinModel("torus", 512);
  const PlanarImage d = syntheticErosion(model, kWindFromLeft);
  for (const char* view :
       {"azimuth=240", "azimuth=260", "azimuth=280", "azimuth=300", "azimuth=70"}) {
    SCOPED_TRACE(view);
    const Comparison c =
        compareModes(model, d, parseCamera(view, "test"), std::string("torus_rim_") + (view + 8));
    EXPECT_LE(testing::holesInsideSilhouette(c.mesh.coverage, c.relief.coverage, c.mesh.width,
                                             c.mesh.height),
              3);
    EXPECT_GE(c.iou, 0.97);
  }
}

// At the finer atlas as well (more texels per base triangle, longer walks).
TEST(ReliefVsMesh, ErodedTorusFineAtlas) {
  const ModelBundle& model = builtinModel("torus", 1024);
  const Comparison c =
      compareModes(model, syntheticErosion(model, kWindFromLeft), Camera{}, "torus_1024", 600);
  EXPECT_GE(c.psnr, 30.0);
  EXPECT_GE(c.iou, 0.97);
}

// A handful of texels far below the shell (a bake that ran through a thin part of a mesh leaves
// such spikes: the corpus armadillo had 17 texels 2-75% of its diagonal deep) must stay local:
// the march's depth scale ignores the deepest faces and its shortest step follows the entry
// face's ring, so the rest of the frame is as without them. It was not: every ray stepped as
// if the whole model were that deep (the armadillo's relief frame fell to 25 dB against mesh
// mode, IoU 0.78).
TEST(ReliefVsMesh, DeepSpikesStayLocal) {
  const ModelBundle& model = builtinModel("torus", 512);
  const PlanarImage d = syntheticErosion(model, kWindFromLeft);
  PlanarImage spiky = d;
  const double diagonal = model.diagonal();
  int spikes = 0;
  for (size_t i = 0; i < spiky.data.size() && spikes < 12; i += spiky.data.size() / 97)
    if (model.valid[i]) {
      spiky.data[i] += float(0.5 * diagonal);
      ++spikes;
    }
  ASSERT_EQ(spikes, 12);
  RenderOptions o;
  o.width = o.height = 400;
  Renderer r(o);
  r.setModel(model);
  r.setDisplacement(d);
  const RenderResult clean = r.render(Camera{}, kWindFromLeft);
  r.setDisplacement(spiky);
  const RenderResult with_spikes = r.render(Camera{}, kWindFromLeft);
  dumpFrame(with_spikes, "torus_spikes");
  const double psnr = psnrRgb(clean.rgba, with_spikes.rgba);
  const double iou = maskIoU(clean.coverage, with_spikes.coverage);
  std::printf("spikes: PSNR %.2f dB, IoU %.4f against the frame without them\n", psnr, iou);
  EXPECT_GE(psnr, 45.0);  // before the fix: 35.2 dB, IoU 0.986
  EXPECT_GE(iou, 0.995);
}

// Fraction of object pixels and the standard deviation of the luminance over them.
void frameStats(const RenderResult& f, double& coverage, double& luma_sd) {
  double sum = 0, sum2 = 0;
  size_t count = 0;
  for (size_t i = 0; i < f.coverage.size(); ++i) {
    if (f.coverage[i] < 128) continue;
    const double y = 0.3 * f.rgba[4 * i] + 0.59 * f.rgba[4 * i + 1] + 0.11 * f.rgba[4 * i + 2];
    sum += y;
    sum2 += y * y;
    ++count;
  }
  coverage = double(count) / double(f.coverage.size());
  const double mean = count ? sum / double(count) : 0;
  luma_sd = count ? std::sqrt(std::max(sum2 / double(count) - mean * mean, 0.0)) : 0;
}

TEST(Frames, NeverBlankOrUniform) {
  for (const char* shape : {"torus", "cggm-cylinder", "relief-cylinder", "sphere"}) {
    SCOPED_TRACE(shape);
    const ModelBundle& model = builtinModel(shape, 256);
    RenderOptions o;
    o.width = o.height = 320;
    Renderer r(o);
    r.setModel(model);
    for (const RenderMode mode : {RenderMode::kRelief, RenderMode::kMesh}) {
      o.mode = mode;
      r.setOptions(o);
      for (const char* view :
           {"azimuth=0", "azimuth=120,elevation=-30", "azimuth=250,elevation=60"}) {
        SCOPED_TRACE(view);
        const RenderResult f = r.render(parseCamera(view, "test"), kWindFromLeft);
        double coverage = 0, sd = 0;
        frameStats(f, coverage, sd);
        EXPECT_GT(coverage, 0.03);
        EXPECT_LT(coverage, 0.95);
        EXPECT_GT(sd, 4.0);  // shading varies over the object
        // The background is not uniform either (gradient) and the frame is opaque.
        EXPECT_NE(f.rgba[0], f.rgba[4 * (size_t(f.width) * (f.height - 1))]);
        EXPECT_EQ(f.rgba[3], 255);
      }
    }
  }
}

// Mean absolute RGB difference over the pixels inside [x0, x1) of the object's bounding box.
double regionDifference(const RenderResult& a, const RenderResult& b, double from, double to) {
  int xmin = a.width, xmax = -1;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const size_t i = size_t(y) * a.width + x;
      if (a.coverage[i] > 127 || b.coverage[i] > 127) {
        xmin = std::min(xmin, x);
        xmax = std::max(xmax, x);
      }
    }
  const int x0 = xmin + int(from * (xmax - xmin)), x1 = xmin + int(to * (xmax - xmin));
  double sum = 0;
  size_t count = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = x0; x < x1; ++x) {
      const size_t i = size_t(y) * a.width + x;
      if (a.coverage[i] < 128 && b.coverage[i] < 128) continue;
      for (int c = 0; c < 3; ++c) sum += std::abs(int(a.rgba[4 * i + c]) - int(b.rgba[4 * i + c]));
      ++count;
    }
  return count ? sum / (3.0 * double(count)) : 0.0;
}

// Wind from -x: the torus changes on its left (windward) side and much less on its right (lee)
// side, measured in image space between the uneroded and the eroded frame.
TEST(Erosion, VisibleWhereTheWindHits) {
  const ModelBundle& model = builtinModel("torus", 512);
  RenderOptions o;
  o.wind_marker = false;
  Renderer r(o);
  r.setModel(model);
  const Camera front = parseCamera("elevation=0", "test");  // x to the right in the image
  const RenderResult before = r.render(front);
  r.setDisplacement(syntheticErosion(model, kWindFromLeft));
  const RenderResult after = r.render(front);
  dumpFrame(before, "erosion_before");
  dumpFrame(after, "erosion_after");
  const double windward = regionDifference(before, after, 0.0, 0.2);
  const double lee = regionDifference(before, after, 0.8, 1.0);
  std::printf("windward %.2f, lee %.2f (mean |dRGB|)\n", windward, lee);
  EXPECT_GT(windward, 3.0);
  EXPECT_LT(lee, 0.5 * windward);
}

TEST(Erosion, HeatMapMarksErodedAndDeposited) {
  const ModelBundle& model = builtinModel("torus", 256);
  RenderOptions o;
  o.width = o.height = 400;
  o.heatmap = true;
  o.wind_marker = false;
  Renderer r(o);
  r.setModel(model);
  const PlanarImage d = syntheticErosion(model, kWindFromLeft);
  PlanarImage eroded(d.width, d.height, 1), deposited(d.width, d.height, 1);
  for (size_t i = 0; i < d.data.size(); ++i)
    eroded.data[i] = d.data[i] - model.displacement.data[i];
  r.setDisplacement(d, &eroded, &deposited);
  const RenderResult f = r.render(parseCamera("elevation=0", "test"));
  dumpFrame(f, "heatmap");
  // Red on the outer windward (left) side, not on the outer lee (right) side: mean (R - B) over
  // the outer 15% of the object's width on each side. (The inner wall of the right half faces
  // the wind too, so halves would not do.)
  int xmin = f.width, xmax = 0;
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x)
      if (f.coverage[size_t(y) * f.width + x] > 127) {
        xmin = std::min(xmin, x);
        xmax = std::max(xmax, x);
      }
  const int band = (xmax - xmin) * 15 / 100;
  double left = 0, right = 0;
  size_t nl = 0, nr = 0;
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) {
      const size_t i = size_t(y) * f.width + x;
      if (f.coverage[i] < 128) continue;
      const double red = double(f.rgba[4 * i]) - double(f.rgba[4 * i + 2]);
      if (x < xmin + band) {
        left += red;
        ++nl;
      } else if (x > xmax - band) {
        right += red;
        ++nr;
      }
    }
  ASSERT_GT(nl, 0u);
  ASSERT_GT(nr, 0u);
  EXPECT_GT(left / double(nl), right / double(nr) + 20.0);
}

// The wind-source ball is in the frame, on the wind's side of the object.
TEST(Frames, WindMarkerInFrameOnTheWindSide) {
  const ModelBundle& model = builtinModel("torus", 256);
  RenderOptions o;
  o.width = o.height = 300;
  Renderer r(o);
  r.setModel(model);
  const Camera front = parseCamera("elevation=0", "test");
  const RenderResult with = r.render(front, kWindFromLeft);
  const RenderResult without = r.render(front);
  size_t changed = 0, left = 0;
  for (int y = 0; y < with.height; ++y)
    for (int x = 0; x < with.width; ++x) {
      const size_t i = size_t(y) * with.width + x;
      if (with.coverage[i] != without.coverage[i]) {
        ++changed;
        left += x < with.width / 4;
      }
    }
  EXPECT_GT(changed, 100u);
  EXPECT_EQ(left, changed);
}

TEST(Frames, EglMatchesOsMesa) {
  const ModelBundle& model = builtinModel("torus", 256);
  RenderOptions o;
  o.width = o.height = 256;
  std::optional<RenderResult> frames[2];
  for (const GlBackend b : {GlBackend::kOsMesa, GlBackend::kEgl}) {
    o.backend = b;
    try {
      Renderer r(o);
      r.setModel(model);
      r.setDisplacement(syntheticErosion(model, kWindFromLeft));
      frames[b == GlBackend::kEgl] = r.render(Camera{}, kWindFromLeft);
      std::printf("%s: %s\n", glBackendName(b).c_str(), r.glDescription().c_str());
    } catch (const Error& e) {
      if (b == GlBackend::kEgl) GTEST_SKIP() << e.what();
      throw;
    }
  }
  EXPECT_GE(psnrRgb(frames[0]->rgba, frames[1]->rgba), 50.0);
}

TEST(Frames, DepthAndNormalBuffers) {
  const ModelBundle& model = builtinModel("sphere", 256);
  RenderOptions o;
  o.width = o.height = 200;
  o.wind_marker = false;
  Renderer r(o);
  r.setModel(model);
  RenderOutputs out;
  out.depth = out.normal = out.linear = true;
  const Camera camera = parseCamera("elevation=0,distance=2", "test");
  const RenderResult f = r.render(camera, std::nullopt, out);
  ASSERT_EQ(f.depth.size(), 200u * 200u);
  ASSERT_EQ(f.normal.size(), 3u * 200u * 200u);
  ASSERT_EQ(f.rgba_linear.size(), 4u * 200u * 200u);
  // Centre pixel: the sphere's front (radius 1 at distance 2 * diagonal from its centre).
  const size_t c = 100 * 200 + 100;
  const double diagonal = 2.0 * std::sqrt(3.0);
  EXPECT_NEAR(f.depth[c], 2.0 * diagonal - 1.0, 0.02);
  EXPECT_NEAR(f.normal[3 * c + 2], 1.0, 0.02);
  EXPECT_TRUE(std::isinf(f.depth[0]));
  EXPECT_EQ(f.normal[0], 0.0f);
  for (size_t i = 0; i < f.depth.size(); ++i)
    if (f.coverage[i] == 255) {
      const double len = std::hypot(f.normal[3 * i], f.normal[3 * i + 1], f.normal[3 * i + 2]);
      ASSERT_NEAR(len, 1.0, 1e-2) << i;
    }
}

TEST(Frames, SelfShadowsDarkenOnlyRelief) {
  const ModelBundle& model = builtinModel("relief-cylinder", 256);
  RenderOptions o;
  o.width = o.height = 300;
  o.wind_marker = false;
  Renderer r(o);
  r.setModel(model);
  const RenderResult lit = r.render(Camera{});
  o.self_shadows = true;
  r.setOptions(o);
  const RenderResult shadowed = r.render(Camera{});
  dumpFrame(shadowed, "self_shadows");
  size_t darker = 0, brighter = 0;
  for (size_t i = 0; i < lit.coverage.size(); ++i) {
    const int a = lit.rgba[4 * i] + lit.rgba[4 * i + 1],
              b = shadowed.rgba[4 * i] + shadowed.rgba[4 * i + 1];
    darker += b < a - 8;
    brighter += b > a + 8;
  }
  EXPECT_GT(darker, 100u);
  EXPECT_LT(brighter, darker / 20 + 10);
  EXPECT_GE(maskIoU(lit.coverage, shadowed.coverage), 0.999);
}

// The eye inside the model's bounding box (in the torus hole, close to the inner wall): the
// back-face pass runs (the near plane could cut the shell) and changes nothing that is right.
TEST(Frames, EyeInsideTheBoundingBox) {
  const ModelBundle& model = builtinModel("torus", 256);
  RenderOptions o;
  o.width = o.height = 200;
  o.wind_marker = false;
  Renderer r(o);
  r.setModel(model);
  r.setDisplacement(syntheticErosion(model, kWindFromLeft));
  const Camera inside =
      parseCamera("target=0:0:0,azimuth=90,elevation=0,distance=0.05,fov=90", "test");
  const RenderResult relief = r.render(inside);
  o.backfaces = BackfacePass::kNever;
  r.setOptions(o);
  const RenderResult front_only = r.render(inside);
  o.mode = RenderMode::kMesh;
  r.setOptions(o);
  const RenderResult mesh = r.render(inside);
  dumpFrame(relief, "inside_relief");
  dumpFrame(mesh, "inside_mesh");
  EXPECT_GE(maskIoU(relief.coverage, mesh.coverage), 0.97);
  EXPECT_GE(psnrRgb(relief.rgba, mesh.rgba), 28.0);
  EXPECT_GE(psnrRgb(relief.rgba, front_only.rgba), 40.0);
}

TEST(Options, ParseModeSizeCameraBackground) {
  EXPECT_EQ(parseRenderMode("relief", "--mode"), RenderMode::kRelief);
  EXPECT_EQ(parseRenderMode("mesh", "--mode"), RenderMode::kMesh);
  EXPECT_THROW(parseRenderMode("fast", "--mode"), InputError);
  try {
    parseRenderMode("fast", "--mode");
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--mode"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("fast"), std::string::npos);
  }
  EXPECT_EQ(parseFrameSize("800x600", "--size"), (std::pair<int, int>{800, 600}));
  EXPECT_EQ(parseFrameSize("256", "--size"), (std::pair<int, int>{256, 256}));
  for (const char* bad : {"0x800", "800x0", "9000x10", "10x8193", "abc", "800x", "-5x5", "80x80x3"})
    EXPECT_THROW(parseFrameSize(bad, "--size"), InputError) << bad;

  const Camera c =
      parseCamera("azimuth=30, elevation=-10,distance=2.5,fov=50,target=1:2:3", "--camera");
  EXPECT_DOUBLE_EQ(c.azimuth, 30);
  EXPECT_DOUBLE_EQ(c.elevation, -10);
  EXPECT_DOUBLE_EQ(c.distance, 2.5);
  EXPECT_DOUBLE_EQ(c.fov, 50);
  ASSERT_TRUE(c.target);
  EXPECT_DOUBLE_EQ((*c.target)[2], 3);
  const Camera round_trip = parseCamera(cameraToString(c), "x");
  EXPECT_DOUBLE_EQ(round_trip.fov, 50);
  EXPECT_DOUBLE_EQ(parseCamera("az=5", "x").azimuth, 5);
  for (const char* bad : {"azimuth=abc", "zoom=2", "elevation=95", "distance=0", "fov=180",
                          "azimuth", "target=1:2", "azimuth=nan"})
    EXPECT_THROW(parseCamera(bad, "--camera"), InputError) << bad;

  EXPECT_EQ(parseBackground("transparent", "x").kind, Background::Kind::kTransparent);
  EXPECT_EQ(parseBackground("#ff8000", "x").top[1], 128.0f / 255.0f);
  EXPECT_FLOAT_EQ(parseBackground("0.1,0.2,0.3", "x").bottom[2], 0.3f);
  for (const char* bad : {"blue", "#12345", "1,2,3", "0.1,0.2"})
    EXPECT_THROW(parseBackground(bad, "--background"), InputError) << bad;

  RenderOptions o;
  o.width = 0;
  EXPECT_THROW(validateRenderOptions(o, "x"), InputError);
  o.width = 8193;
  EXPECT_THROW(validateRenderOptions(o, "x"), InputError);
  o.width = 800;
  o.linear_steps = 1;
  EXPECT_THROW(validateRenderOptions(o, "x"), InputError);
  EXPECT_THROW(Renderer{o}, InputError);
}

TEST(Options, TransparentBackgroundKeepsAlpha) {
  const ModelBundle& model = builtinModel("torus", 256);
  RenderOptions o;
  o.width = o.height = 160;
  o.background = parseBackground("transparent", "x");
  Renderer r(o);
  r.setModel(model);
  const RenderResult f = r.render(Camera{});
  EXPECT_EQ(f.rgba[3], 0);
  const size_t centre_of_ring = size_t(80) * 160 + 80 - 50;
  EXPECT_EQ(f.rgba[4 * centre_of_ring + 3], f.coverage[centre_of_ring]);
}

TEST(Options, SupersamplingSmoothsEdges) {
  const ModelBundle& model = builtinModel("sphere", 256);
  RenderOptions o;
  o.width = o.height = 200;
  o.supersample = 2;
  o.wind_marker = false;
  Renderer r(o);
  r.setModel(model);
  const RenderResult f = r.render(Camera{});
  size_t partial = 0;
  for (const uint8_t c : f.coverage) partial += c > 0 && c < 255;
  EXPECT_GT(partial, 100u);  // anti-aliased silhouette
}

TEST(Renderer, RejectsMismatchedMaps) {
  const ModelBundle& model = builtinModel("torus", 128);
  Renderer r(RenderOptions{});
  EXPECT_THROW(r.setDisplacement(PlanarImage(128, 128, 1)), Error);  // before setModel
  r.setModel(model);
  EXPECT_THROW(r.setDisplacement(PlanarImage(64, 64, 1)), InputError);
  EXPECT_THROW(r.setDisplacement(PlanarImage(128, 128, 2)), InputError);
  ModelBundle broken = model;
  broken.base_normal = PlanarImage(4, 4, 3);
  EXPECT_THROW(r.setModel(broken), InputError);
}

}  // namespace
}  // namespace windworn
