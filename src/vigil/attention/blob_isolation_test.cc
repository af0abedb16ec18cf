#include "vigil/attention/blob_isolation.h"

#include <gtest/gtest.h>

#include <random>

#include "vigil/attention/test_scene.h"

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

TEST(OtherBlobs, LeavesABlobWhoseBoxReachesIntoTheBallsAlone) {
  // An arc around the ball: its box overlaps the ball's, so excising it
  // would cut the ball; it is left to the ballness test.
  TestImage img(80, 80);
  attention_testing::paint_disc(img, 40.0, 40.0, 10.0, 200);
  attention_testing::paint_rect(img, PixelRect{25, 20, 55, 22}, 200);
  attention_testing::paint_rect(img, PixelRect{25, 20, 27, 45}, 200);
  EXPECT_TRUE(other_blobs(img.view(), PixelRect{0, 0, 80, 80}, 100).empty());
}

TEST(OtherBlobs, ClipsToTheImageSkipsExcisedPixelsAndRefusesLargeRectangles) {
  TestImage img(60, 60);
  attention_testing::paint_disc(img, 30.0, 30.0, 8.0, 200);
  attention_testing::paint_disc(img, 5.0, 5.0, 2.0, 200);
  const PixelRect beyond{-20, -20, 90, 90};
  EXPECT_EQ(other_blobs(img.view(), beyond, 100).size(), 1u);
  const PixelRect speck_owner{0, 0, 10, 10};  // another window's pixels
  EXPECT_TRUE(other_blobs(img.view(), beyond, 100, std::span(&speck_owner, 1)).empty());
  EXPECT_TRUE(other_blobs(img.view(), beyond, 100, {}, 100).empty());
  EXPECT_TRUE(other_blobs(ImageView{}, beyond, 100).empty());
  EXPECT_TRUE(other_blobs(img.view(), PixelRect{10, 10, 10, 40}, 100).empty());
}

}  // namespace
}  // namespace vigil
