// Frame ranges (A-B[:STEP], 1-based, inclusive) and shards (I/N): what they select, how a
// turntable is split into array tasks, and their refusals.
#include <gtest/gtest.h>

#include <numeric>
#include <string>

#include "windworn/error.h"
#include "windworn/frame_range.h"

namespace windworn {
namespace {

TEST(FrameRange, ParsesTheRenderFarmForms) {
  const FrameRange r = parseFrameRange("3-11:4", "--frames");
  EXPECT_EQ(r.frames(), (std::vector<int>{3, 7, 11}));
  EXPECT_TRUE(r.contains(7));
  EXPECT_FALSE(r.contains(5));
  EXPECT_FALSE(r.contains(15));
  EXPECT_EQ(r.toString(), "3-11:4");
  EXPECT_EQ(parseFrameRange("2-4", "--frames").frames(), (std::vector<int>{2, 3, 4}));
  EXPECT_EQ(parseFrameRange("2-4", "--frames").toString(), "2-4");
  EXPECT_EQ(parseFrameRange("5", "--frames").frames(), (std::vector<int>{5}));
  EXPECT_EQ(parseFrameRange("5-5", "--frames").toString(), "5");
  EXPECT_EQ(parseFrameRange("1-10:3", "--frames").frames(), (std::vector<int>{1, 4, 7, 10}));
}

TEST(FrameRange, RefusesWhatIsNotARange) {
  for (const char* bad : {"", "0-3", "4-2", "1-3:0", "-3", "1-", "a-b", "1-3:", "1 -3", "+1-3",
                          "1-3:2:1", "1,3", "2-x"}) {
    try {
      parseFrameRange(bad, "--frames");
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("--frames: ", 0), 0u) << e.what();
    }
  }
}

TEST(FrameRange, MustLieWithinTheFramesOfTheRun) {
  EXPECT_NO_THROW(checkFrameRange(parseFrameRange("1-36", "f"), 1, 36, "turntable frames", "f"));
  EXPECT_THROW(checkFrameRange(parseFrameRange("30-37", "f"), 1, 36, "turntable frames", "f"),
               InputError);
  EXPECT_THROW(checkFrameRange(parseFrameRange("1-2", "f"), 1, 0, "turntable frames", "f"),
               InputError);
  EXPECT_THROW(checkFrameRange(parseFrameRange("3", "f"), 4, 8, "steps", "f"), InputError);
}

TEST(FrameRange, SplitCoversEveryFrameOnceInOrder) {
  for (int count : {1, 7, 36}) {
    for (int tasks : {1, 4, 5, 40}) {
      const std::vector<FrameRange> parts = splitFrames(count, tasks);
      EXPECT_EQ(int(parts.size()), std::min(count, tasks));
      int next = 1;
      for (const FrameRange& p : parts) {
        EXPECT_EQ(p.first, next);
        EXPECT_EQ(p.step, 1);
        EXPECT_LE(p.last - p.first, count / int(parts.size()));  // sizes differ by one at most
        next = p.last + 1;
      }
      EXPECT_EQ(next, count + 1);
    }
  }
  EXPECT_TRUE(splitFrames(0, 4).empty());
}

TEST(Shard, AssignsEveryRunToExactlyOneShard) {
  const int n = 3;
  for (int run = 0; run < 10; ++run) {
    int owners = 0;
    for (int i = 0; i < n; ++i) owners += parseShard(std::to_string(i) + "/3", "--shard").owns(run);
    EXPECT_EQ(owners, 1) << run;
  }
  EXPECT_TRUE(parseShard("1/3", "--shard").owns(4));
  EXPECT_FALSE(parseShard("1/3", "--shard").owns(5));
  for (const char* bad : {"3/3", "-1/3", "1/0", "1", "1/3/4", "a/b", "", " 1/3"})
    EXPECT_THROW(parseShard(bad, "--shard"), InputError) << bad;
}

}  // namespace
}  // namespace windworn
