#include "vigil/stereo/attention/blob_isolation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "vigil/stereo/attention/test_scene.h"

namespace vigil {
namespace {

using attention_testing::TestImage;

TEST(OtherBlobs, ReturnsEveryComponentButTheLargest) {
  TestImage img(120, 100);
  attention_testing::paint_disc(img, 50.0, 50.0, 12.0, 200);  // the ball
  attention_testing::paint_disc(img, 20.0, 20.0, 2.0, 200);   // a speck
  attention_testing::paint_rect(img, PixelRect{80, 70, 84, 73}, 200);  // a glint
  const std::vector<PixelRect> others = other_blobs(img.view(), PixelRect{0, 0, 120, 100}, 100);
  ASSERT_EQ(others.size(), 2u);
  // Row-major discovery: the speck first, then the glint; each box holds
  // its blob exactly.
  EXPECT_TRUE(others[0].contains(20, 20));
  EXPECT_LE(others[0].width(), 5);
  EXPECT_EQ(others[1].x0, 80);
  EXPECT_EQ(others[1].y0, 70);
  EXPECT_EQ(others[1].x1, 84);
  EXPECT_EQ(others[1].y1, 73);
  for (const PixelRect& r : others) EXPECT_FALSE(r.contains(50, 50));
}

TEST(OtherBlobs, DiagonalNeighboursAreOneComponent) {
  TestImage img(40, 40);
  attention_testing::paint_disc(img, 20.0, 20.0, 6.0, 200);
  // A chain of pixels touching only at corners, leading away from the disc
  // (its first pixel touches the disc's (24, 24) at a corner).
  for (int i = 0; i < 5; ++i) attention_testing::paint_rect(img, PixelRect{25 + i, 25 + i, 26 + i, 26 + i}, 200);
  ASSERT_GE(img.view().at(24, 24), 100);
  ASSERT_LT(img.view().at(25, 24), 100);
  EXPECT_TRUE(other_blobs(img.view(), PixelRect{0, 0, 40, 40}, 100).empty());
}

TEST(OtherBlobs, ABlobAroundTheBallIsCutBackToWhereItLiesBesideIt) {
  // An arc above and left of the ball: its box overlaps the ball's, more
  // thinly along y, so it is cut back there, to the part above the ball.
  TestImage img(80, 80);
  attention_testing::paint_disc(img, 40.0, 40.0, 10.0, 200);
  attention_testing::paint_rect(img, PixelRect{25, 20, 55, 22}, 200);
  attention_testing::paint_rect(img, PixelRect{25, 20, 27, 45}, 200);
  const std::vector<PixelRect> others = other_blobs(img.view(), PixelRect{0, 0, 80, 80}, 100);
  ASSERT_EQ(others.size(), 1u);
  EXPECT_EQ(others[0].x0, 25);
  EXPECT_EQ(others[0].x1, 55);
  EXPECT_EQ(others[0].y0, 20);
  EXPECT_EQ(others[0].y1, 30);  // the ball's box starts at row 30
  // A blob inside the ball's box on both axes (a glint on the ball) stays.
  TestImage glint(80, 80);
  attention_testing::paint_disc(glint, 40.0, 40.0, 10.0, 200);
  attention_testing::paint_rect(glint, PixelRect{31, 31, 33, 33}, 0);
  attention_testing::paint_rect(glint, PixelRect{32, 32, 33, 33}, 200);
  EXPECT_TRUE(other_blobs(glint.view(), PixelRect{0, 0, 80, 80}, 100).empty());
}

TEST(OtherBlobs, ASpeckTouchingTheBallOnlyThroughItsDimRimIsApart) {
  // At the bright threshold the speck is apart from the ball; its rim (dim,
  // above a support threshold) touches the ball's. The returned rectangle
  // holds the speck and its rim, and none of the ball's box grown by the
  // halo.
  TestImage img(80, 80);
  attention_testing::paint_disc(img, 40.0, 40.0, 10.0, 200);  // x 30..50
  attention_testing::paint_rect(img, PixelRect{24, 38, 28, 42}, 200);  // the speck
  attention_testing::paint_rect(img, PixelRect{28, 38, 30, 42}, 60);   // its dim rim, up to the ball
  const std::vector<PixelRect> bright = other_blobs(img.view(), PixelRect{0, 0, 80, 80}, 100, {}, 1);
  ASSERT_EQ(bright.size(), 1u);
  EXPECT_EQ(bright[0].x0, 23);
  EXPECT_EQ(bright[0].x1, 29);  // the ball's box grown by 1 starts at x = 29
  EXPECT_EQ(bright[0].y0, 37);
  EXPECT_EQ(bright[0].y1, 43);
  // At the dim level the two are one blob.
  EXPECT_TRUE(other_blobs(img.view(), PixelRect{0, 0, 80, 80}, 50, {}, 1).empty());
}

TEST(OtherBlobs, ANeighbourOffTheBallsCornerIsReturnedAsItsOwnRunsAndDimOnesStay) {
  // A speck off the ball's lower right, inside the ball's box on both axes'
  // ranges in part: cut back, its box would lose most of it.
  TestImage img(80, 80);
  attention_testing::paint_disc(img, 40.0, 40.0, 10.0, 200);  // box x, y 30..50
  attention_testing::paint_rect(img, PixelRect{49, 48, 53, 52}, 200);  // the speck, apart at any corner
  attention_testing::paint_rect(img, PixelRect{20, 60, 23, 62}, 60);   // a dim one, off the ball's box
  ASSERT_GE(img.view().at(47, 47), 100);  // the ball's last pixel on the diagonal
  ASSERT_LT(img.view().at(48, 47), 100);
  ASSERT_LT(img.view().at(48, 48), 100);
  const std::vector<PixelRect> cut = other_blobs(img.view(), PixelRect{0, 0, 80, 80}, 50);
  ASSERT_EQ(cut.size(), 2u);
  EXPECT_LT(cut[0].area(), 16);  // the speck's box, cut back off the ball's
  const std::vector<PixelRect> runs = other_blobs(img.view(), PixelRect{0, 0, 80, 80}, 50, {}, 0, 1 << 16, 0, true);
  // The speck's four equal runs are one strip; the dim blob, off the ball's
  // box, is its box as before.
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].x0, 49);
  EXPECT_EQ(runs[0].x1, 53);
  EXPECT_EQ(runs[0].y0, 48);
  EXPECT_EQ(runs[0].y1, 52);
  EXPECT_EQ(runs[1].x0, 20);
  EXPECT_EQ(runs[1].y0, 60);
  // The dim blob's brightest pixel (60) is below the peak asked for.
  const std::vector<PixelRect> bright = other_blobs(img.view(), PixelRect{0, 0, 80, 80}, 50, {}, 0, 1 << 16, 100, true);
  ASSERT_EQ(bright.size(), 1u);
  EXPECT_EQ(bright[0].x0, 49);
  // None of the ball's pixels is excised.
  for (const PixelRect& r : runs)
    for (int y = r.y0; y < r.y1; ++y)
      for (int x = r.x0; x < r.x1; ++x) EXPECT_GT(std::hypot(x - 40.0, y - 40.0), 10.0);
}

TEST(OtherBlobs, ClipsToTheImageSkipsExcisedPixelsAndRefusesLargeRectangles) {
  TestImage img(60, 60);
  attention_testing::paint_disc(img, 30.0, 30.0, 8.0, 200);
  attention_testing::paint_disc(img, 5.0, 5.0, 2.0, 200);
  const PixelRect beyond{-20, -20, 90, 90};
  EXPECT_EQ(other_blobs(img.view(), beyond, 100).size(), 1u);
  const PixelRect speck_owner{0, 0, 10, 10};  // another window's pixels
  EXPECT_TRUE(other_blobs(img.view(), beyond, 100, std::span(&speck_owner, 1)).empty());
  EXPECT_TRUE(other_blobs(img.view(), beyond, 100, {}, 0, 100).empty());
  EXPECT_TRUE(other_blobs(ImageView{}, beyond, 100).empty());
  EXPECT_TRUE(other_blobs(img.view(), PixelRect{10, 10, 10, 40}, 100).empty());
}

}  // namespace
}  // namespace vigil
