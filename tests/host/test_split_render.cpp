// A turntable rendered in frame ranges (as render-farm or Slurm array tasks do) and assembled:
// the same files, byte for byte, as one `windworn render`, including the contact sheet and,
// with ffmpeg on the PATH, the video.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <fmt/format.h>

#include "cli_test_util.h"
#include "tree_compare.h"

namespace windworn {
namespace {
namespace fs = std::filesystem;

class SplitRender : public test::CliSuite<SplitRender> {
 protected:
  static test::CliResult render(const fs::path& out, const std::string& extra) {
    return run(fmt::format("render {} -o {} --turntable 6 --size 64x64 -q {}", model.string(),
                           out.string(), extra));
  }
};

TEST_F(SplitRender, FrameRangesPlusAssembleEqualOneRender) {
  const fs::path one = dir / "one", split = dir / "split";
  ASSERT_EQ(render(one, "").code, 0);
  for (const char* range : {"1-2", "3-6"}) {
    const test::CliResult r = render(split, fmt::format("--frames {}", range));
    ASSERT_EQ(r.code, 0) << r.log;
  }
  // The ranges wrote turntable frames only; the still frame, sheet and video are --assemble's.
  EXPECT_EQ(test::treeFiles(split).size(), 6u);
  const test::CliResult assembled = render(split, "--assemble");
  ASSERT_EQ(assembled.code, 0) << assembled.log;
  EXPECT_TRUE(fs::exists(split / "contact_sheet.png"));
  if (test::runShell("command -v ffmpeg > /dev/null") == 0) {
    EXPECT_TRUE(fs::exists(split / "turntable.mp4"));
  }
  const std::vector<std::string> diffs = test::treeDifferences(one, split);
  std::string list;
  for (const std::string& d : diffs) list += d + "\n";
  EXPECT_TRUE(diffs.empty()) << list;
}

TEST_F(SplitRender, AStepRangeRendersEveryStepThFrameOnly) {
  const fs::path one = dir / "one-b", part = dir / "stepped";
  ASSERT_EQ(render(one, "").code, 0);
  ASSERT_EQ(render(part, "--frames 2-6:2").code, 0);
  EXPECT_EQ(
      test::treeFiles(part),
      (std::set<std::string>{"turntable.0002.png", "turntable.0004.png", "turntable.0006.png"}));
  for (const std::string& f : test::treeFiles(part))
    EXPECT_EQ(test::fileBytes(part / f), test::fileBytes(one / f)) << f;
  // Assembling with frames missing names the first missing one and writes nothing.
  test::expectInputError(render(part, "--assemble"),
                         (part / "turntable.0001.png").string() + ": missing");
  EXPECT_FALSE(fs::exists(part / "contact_sheet.png"));
}

TEST_F(SplitRender, ExrFramesAssembleToTheSheetOfOneRenderWithinALevel) {
  // The sheet of EXR files is made from their half floats (premultiplied, linear), the one-run
  // sheet from the frames' floats: the same colours to within one 8-bit level.
  const fs::path one = dir / "exr-one", split = dir / "exr-split";
  ASSERT_EQ(render(one, "--format exr").code, 0);
  ASSERT_EQ(render(split, "--format exr --frames 1-6").code, 0);
  ASSERT_EQ(render(split, "--format exr --assemble").code, 0);
  OIIO::ImageBuf a((one / "contact_sheet.png").string()), b((split / "contact_sheet.png").string());
  const OIIO::ImageBufAlgo::CompareResults c = OIIO::ImageBufAlgo::compare(a, b, 1.5f / 255, 0);
  EXPECT_FALSE(c.error) << a.geterror() << b.geterror();
  EXPECT_EQ(c.nfail, 0u) << "max error " << c.maxerror;
  EXPECT_EQ(a.spec().width, b.spec().width);
}

}  // namespace
}  // namespace windworn
