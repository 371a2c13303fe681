// `windworn render` as a library call: file names and formats, turntables and contact sheets,
// EXR channels, per-step frames, bad input (one-line InputError naming the flag or file) and no
// partial files under final names.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>

#include <OpenImageIO/imageio.h>

#include "temp_dir.h"
#include "windworn/error.h"
#include "windworn/image_output.h"
#include "windworn/parametric.h"
#include "windworn/render_bench.h"
#include "windworn/render_command.h"
#include "windworn/step_frames.h"
#include "windworn/turntable_video.h"

namespace windworn {
namespace {

namespace fs = std::filesystem;

/// The built-in torus at 128^2, built once per process.
const ModelBundle& torus128() {
  static const ModelBundle model = [] {
    ParametricOptions o;
    o.shape = "torus";
    o.resolution = 128;
    return makeParametricModel(o);
  }();
  return model;
}

class RenderCommand : public ::testing::Test {
 protected:
  static std::unique_ptr<test::TempDir> tmp;
  static fs::path dir;
  static void SetUpTestSuite() {
    tmp = std::make_unique<test::TempDir>("render-command");
    dir = tmp->path();
    const ModelBundle& model = torus128();
    writeModelBundle(dir / "model", model);
    StateData state;
    state.step = 3;
    state.displacement = syntheticErosion(model, {-1, 0, 0});
    state.offset = state.eroded_total = state.deposited_total = PlanarImage(128, 128, 1);
    for (size_t i = 0; i < state.offset.data.size(); ++i) {
      state.offset.data[i] = state.displacement.data[i] - model.displacement.data[i];
      state.eroded_total.data[i] = std::max(state.offset.data[i], 0.0f);
    }
    state.info = {{"resolved", {{"wind_from_unit", {-1.0, 0.0, 0.0}}}}};
    writeStateBundle(dir / "state", model, state, {});
  }
  static void TearDownTestSuite() { tmp.reset(); }

  static RenderCommandOptions options(const std::string& input, const std::string& out) {
    RenderCommandOptions o;
    o.input = dir / input;
    o.output = dir / out;
    o.width = o.height = 96;
    o.quiet = true;
    o.video = false;
    return o;
  }

  static void expectInputError(const RenderCommandOptions& o, const std::string& needle) {
    try {
      renderCommand(o);
      ADD_FAILURE() << "no InputError, expected one naming " << needle;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(needle), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  }

  static std::vector<std::string> files(const fs::path& d) {
    std::vector<std::string> names;
    if (!fs::exists(d)) return names;
    for (const auto& e : fs::directory_iterator(d)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
};
std::unique_ptr<test::TempDir> RenderCommand::tmp;
fs::path RenderCommand::dir;

TEST_F(RenderCommand, ModelFramesTurntableAndContactSheet) {
  RenderCommandOptions o = options("model", "model_frames");
  o.turntable = 4;
  const nlohmann::json summary = renderCommand(o);
  EXPECT_EQ(summary["step"], 0);
  EXPECT_EQ(summary["frames"], 5);
  EXPECT_EQ(
      files(o.output),
      (std::vector<std::string>{"contact_sheet.png", "step.0000.png", "turntable.0001.png",
                                "turntable.0002.png", "turntable.0003.png", "turntable.0004.png"}));
  auto in = OIIO::ImageInput::open((o.output / "turntable.0002.png").string());
  ASSERT_TRUE(in);
  EXPECT_EQ(in->spec().width, 96);
  EXPECT_EQ(in->spec().nchannels, 3);  // an opaque background: RGB
  in.reset();
  auto sheet = OIIO::ImageInput::open((o.output / "contact_sheet.png").string());
  ASSERT_TRUE(sheet);
  EXPECT_GT(sheet->spec().width, 2 * 96);  // 2 x 2 thumbnails (frames are smaller than 200)
}

TEST_F(RenderCommand, StateFrameIsNamedAfterItsStep) {
  RenderCommandOptions o = options("state", "state_frames");
  const nlohmann::json summary = renderCommand(o);
  EXPECT_EQ(summary["kind"], "state");
  EXPECT_EQ(files(o.output), (std::vector<std::string>{"contact_sheet.png", "step.0003.png"}));
}

TEST_F(RenderCommand, ExrHasDepthAndNormalChannels) {
  RenderCommandOptions o = options("state", "exr_frames");
  o.format = "exr";
  o.contact_sheet = false;
  renderCommand(o);
  auto in = OIIO::ImageInput::open((o.output / "step.0003.exr").string());
  ASSERT_TRUE(in);
  const OIIO::ImageSpec spec = in->spec();
  EXPECT_EQ(spec.channelnames,
            (std::vector<std::string>{"R", "G", "B", "A", "Z", "N.X", "N.Y", "N.Z"}));
  std::vector<float> px(size_t(spec.width) * spec.height * 8);
  ASSERT_TRUE(in->read_image(0, 0, 0, 8, OIIO::TypeDesc::FLOAT, px.data()));
  size_t object = 0;
  for (size_t i = 0; i < size_t(spec.width) * spec.height; ++i) {
    const float* p = &px[8 * i];
    EXPECT_FLOAT_EQ(p[3], 1.0f);  // opaque: the background is composited
    if (std::isinf(p[4])) {       // background: no depth, no normal
      EXPECT_EQ(p[5] * p[5] + p[6] * p[6] + p[7] * p[7], 0.0f);
      continue;
    }
    ++object;
    EXPECT_GT(p[4], 0.0f);
    EXPECT_NEAR(std::hypot(p[5], p[6], p[7]), 1.0, 0.01);
  }
  EXPECT_GT(object, 500u);
}

TEST_F(RenderCommand, FrameWriterPerStep) {
  const ModelBundle& model = torus128();
  RenderOptions ro;
  ro.width = ro.height = 64;
  FrameWriter writer(model, dir / "steps", ro);
  for (int step = 1; step <= 2; ++step)
    EXPECT_EQ(writer
                  .write(step, syntheticErosion(model, {-1, 0, 0}, 0.005 * step),
                         std::array<double, 3>{-1, 0, 0})
                  .filename(),
              stepFrameName(step));
  EXPECT_EQ(files(dir / "steps"), (std::vector<std::string>{"step.0001.png", "step.0002.png"}));
  std::vector<fs::path> frames = {dir / "steps" / "step.0001.png", dir / "steps" / "step.0002.png"};
  writeContactSheet(frames, dir / "steps" / "sheet.png");
  EXPECT_TRUE(fs::exists(dir / "steps" / "sheet.png"));
}

TEST_F(RenderCommand, NoVideoWithoutFfmpeg) {
  const char* path = std::getenv("PATH");
  const std::string saved = path ? path : "";
  setenv("PATH", (dir / "no-such-bin").c_str(), 1);
  EXPECT_FALSE(encodeTurntableVideo(dir / "model_frames", 4));
  setenv("PATH", saved.c_str(), 1);
  EXPECT_FALSE(fs::exists(dir / "model_frames" / "turntable.mp4"));
}

TEST_F(RenderCommand, BadInput) {
  RenderCommandOptions o = options("model", "bad");
  o.mode = "fast";
  expectInputError(o, "--mode");
  o = options("model", "bad");
  o.width = 0;
  expectInputError(o, "--size");
  o = options("model", "bad");
  o.height = 9000;
  expectInputError(o, "--size");
  o = options("model", "bad");
  o.format = "jpg";
  expectInputError(o, "--format");
  o = options("model", "bad");
  o.camera = "zoom=3";
  expectInputError(o, "--camera");
  o = options("model", "bad");
  o.turntable = -1;
  expectInputError(o, "--turntable");
  // Nothing was created for options rejected up front.
  EXPECT_FALSE(fs::exists(dir / "bad"));

  // Unwritable output: below a regular file, and in /proc.
  std::ofstream(dir / "plain_file") << "x";
  o = options("model", "plain_file/frames");
  expectInputError(o, "plain_file");
  o = options("model", "bad");
  o.output = "/proc/windworn-frames";
  expectInputError(o, "/proc/windworn-frames");

  // Missing input and a bundle with a missing map.
  o = options("nothing_here", "bad");
  expectInputError(o, "nothing_here");
  fs::copy(dir / "model", dir / "broken", fs::copy_options::recursive);
  fs::remove(dir / "broken" / "displacement.exr");
  o = options("broken", "bad");
  expectInputError(o, "displacement");
  EXPECT_FALSE(fs::exists(dir / "bad"));
}

TEST_F(RenderCommand, NoPartialFilesUnderFinalNames) {
  RenderCommandOptions o = options("model", "atomic");
  o.turntable = 2;
  renderCommand(o);
  for (const std::string& name : files(o.output)) {
    EXPECT_EQ(name.find(".tmp-"), std::string::npos) << name;
    EXPECT_NE(name[0], '.') << name;
  }
  // A frame whose write fails leaves no file under its name.
  RenderResult frame;
  frame.width = frame.height = 4;
  frame.rgba.assign(64, 255);
  EXPECT_THROW(writeFrame(dir / "no_dir" / "step.0001.png", frame, FrameFormat::kPng), InputError);
  EXPECT_FALSE(fs::exists(dir / "no_dir" / "step.0001.png"));
}

// PNG frames: RGB when every pixel is opaque, RGBA (coverage kept, straight alpha) otherwise;
// the pixels survive the round trip either way (a partly covered pixel keeps its colour).
TEST_F(RenderCommand, PngChannelsFollowTheAlpha) {
  RenderResult frame;
  frame.width = 5;
  frame.height = 3;
  for (int i = 0; i < 15; ++i)
    for (int c = 0; c < 4; ++c) frame.rgba.push_back(uint8_t(c == 3 ? 255 : 17 * i + 40 * c));
  for (const bool transparent : {false, true}) {
    if (transparent) frame.rgba[4 * 7 + 3] = 90;
    const fs::path file = dir / (transparent ? "rgba.png" : "rgb.png");
    writeFrame(file, frame, FrameFormat::kPng);
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);  // straight alpha, as written
    auto in = OIIO::ImageInput::open(file.string(), &config);
    ASSERT_TRUE(in);
    const int channels = in->spec().nchannels;
    EXPECT_EQ(channels, transparent ? 4 : 3);
    std::vector<uint8_t> px(size_t(15) * channels);
    ASSERT_TRUE(in->read_image(0, 0, 0, channels, OIIO::TypeDesc::UINT8, px.data()));
    for (int i = 0; i < 15; ++i)
      for (int c = 0; c < channels; ++c)
        EXPECT_EQ(px[size_t(i * channels + c)], frame.rgba[size_t(4 * i + c)]) << i << " " << c;
  }
}

// EXR frames store premultiplied colours (the OpenEXR convention); frames hold straight alpha.
TEST_F(RenderCommand, ExrColoursArePremultiplied) {
  RenderResult frame;
  frame.width = 2;
  frame.height = 1;
  frame.rgba_linear = {0.8f, 0.4f, 0.2f, 1.0f, 0.8f, 0.4f, 0.2f, 0.5f};
  const fs::path file = dir / "premultiplied.exr";
  writeFrame(file, frame, FrameFormat::kExr);
  auto in = OIIO::ImageInput::open(file.string());
  ASSERT_TRUE(in);
  ASSERT_EQ(in->spec().nchannels, 4);
  float px[8];
  ASSERT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, px));
  const float expected[8] = {0.8f, 0.4f, 0.2f, 1.0f, 0.4f, 0.2f, 0.1f, 0.5f};
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(px[i], expected[i], 1e-3f) << i;
}

TEST(FrameNames, FourDigitsOneBased) {
  EXPECT_EQ(stepFrameName(7), "step.0007.png");
  EXPECT_EQ(stepFrameName(12, FrameFormat::kExr), "step.0012.exr");
  EXPECT_EQ(turntableFrameName(1), "turntable.0001.png");
  EXPECT_EQ(parseFrameFormat("exr", "--format"), FrameFormat::kExr);
  EXPECT_THROW(parseFrameFormat("tiff", "--format"), InputError);
}

}  // namespace
}  // namespace windworn
