#include "vigil/stereo/attention/full_frame_search.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <tuple>
#include <vector>

#include "vigil/stereo/attention/test_scene.h"

namespace vigil {
namespace {

using attention_testing::TestImage;

cv::Mat as_mat(const TestImage& img) {
  return cv::Mat(img.height, img.width, CV_8UC1, const_cast<std::uint8_t*>(img.pixels.data()),
                 static_cast<std::size_t>(img.stride));
}

// The reference: OpenCV's threshold + connectedComponentsWithStats, and the
// second moments summed over its label image.
std::vector<Blob> opencv_blobs(const TestImage& img, std::uint8_t threshold, int connectivity) {
  cv::Mat binary, labels, stats, centroids;
  // THRESH_BINARY keeps v > thresh: v >= threshold is v > threshold - 1.
  cv::threshold(as_mat(img), binary, threshold - 1.0, 255, cv::THRESH_BINARY);
  const int n = cv::connectedComponentsWithStats(binary, labels, stats, centroids, connectivity, CV_32S);
  std::vector<Blob> blobs(n > 0 ? n - 1 : 0);
  std::vector<double> sxx(n, 0), syy(n, 0), sxy(n, 0);
  for (int y = 0; y < labels.rows; ++y) {
    for (int x = 0; x < labels.cols; ++x) {
      const int l = labels.at<int>(y, x);
      if (l == 0) continue;
      const double dx = x - centroids.at<double>(l, 0), dy = y - centroids.at<double>(l, 1);
      sxx[l] += dx * dx;
      syy[l] += dy * dy;
      sxy[l] += dx * dy;
    }
  }
  for (int l = 1; l < n; ++l) {
    Blob& b = blobs[l - 1];
    b.area_px = stats.at<int>(l, cv::CC_STAT_AREA);
    b.cx_px = centroids.at<double>(l, 0);
    b.cy_px = centroids.at<double>(l, 1);
    b.bbox.x0 = stats.at<int>(l, cv::CC_STAT_LEFT);
    b.bbox.y0 = stats.at<int>(l, cv::CC_STAT_TOP);
    b.bbox.x1 = b.bbox.x0 + stats.at<int>(l, cv::CC_STAT_WIDTH);
    b.bbox.y1 = b.bbox.y0 + stats.at<int>(l, cv::CC_STAT_HEIGHT);
    b.mu20_px2 = sxx[l] / b.area_px;
    b.mu02_px2 = syy[l] / b.area_px;
    b.mu11_px2 = sxy[l] / b.area_px;
  }
  return blobs;
}

void sort_blobs(std::vector<Blob>& b) {
  std::sort(b.begin(), b.end(), [](const Blob& p, const Blob& q) {
    return std::tie(p.bbox.y0, p.bbox.x0, p.area_px, p.cx_px, p.cy_px) <
           std::tie(q.bbox.y0, q.bbox.x0, q.area_px, q.cx_px, q.cy_px);
  });
}

void expect_same_blobs(std::vector<Blob> got, std::vector<Blob> want) {
  ASSERT_EQ(got.size(), want.size());
  sort_blobs(got);
  sort_blobs(want);
  for (std::size_t i = 0; i < got.size(); ++i) {
    SCOPED_TRACE(::testing::Message() << "blob " << i << " at " << want[i].bbox.x0 << "," << want[i].bbox.y0);
    EXPECT_EQ(got[i].area_px, want[i].area_px);
    EXPECT_EQ(got[i].bbox.x0, want[i].bbox.x0);
    EXPECT_EQ(got[i].bbox.y0, want[i].bbox.y0);
    EXPECT_EQ(got[i].bbox.x1, want[i].bbox.x1);
    EXPECT_EQ(got[i].bbox.y1, want[i].bbox.y1);
    EXPECT_NEAR(got[i].cx_px, want[i].cx_px, 1e-9);
    EXPECT_NEAR(got[i].cy_px, want[i].cy_px, 1e-9);
    EXPECT_NEAR(got[i].mu20_px2, want[i].mu20_px2, 1e-6);
    EXPECT_NEAR(got[i].mu02_px2, want[i].mu02_px2, 1e-6);
    EXPECT_NEAR(got[i].mu11_px2, want[i].mu11_px2, 1e-6);
  }
}

BlobSearchOptions keep_all(int connectivity) {
  BlobSearchOptions o;
  o.connectivity = connectivity;
  o.max_blobs = 1 << 30;
  return o;
}

// Camera-like frames: noise, shapes of every size, some cut by the edges,
// single-pixel specks.
TEST(BlobSearch, MatchesOpenCvOnSparseScenes) {
  std::mt19937 rng(101);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int scene = 0; scene < 4; ++scene) {
    TestImage img(1280 - 37 * scene, 1024 - 51 * scene, 0, /*padding=*/scene * 5);
    attention_testing::fill_noise(img, 30.0, 12.0, rng);
    for (int k = 0; k < 40; ++k) {
      const double x = u(rng) * img.width, y = u(rng) * img.height;
      switch (k % 4) {
        case 0: attention_testing::render_ball(img, x, y, 2 + 20 * u(rng)); break;
        case 1: attention_testing::paint_ellipse(img, x, y, 1 + 40 * u(rng), 1 + 8 * u(rng), 3 * u(rng), 180); break;
        case 2: {
          const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
          attention_testing::paint_rect(img, PixelRect{x0, y0, x0 + 1 + static_cast<int>(120 * u(rng)),
                                                       y0 + 1 + static_cast<int>(5 * u(rng))}, 255);
          break;
        }
        default: img.at(static_cast<int>(x), static_cast<int>(y)) = 255;
      }
    }
    for (int connectivity : {8, 4}) {
      SCOPED_TRACE(::testing::Message() << "scene " << scene << " connectivity " << connectivity);
      SearchStats stats;
      const std::vector<Blob> got = find_blobs(img.view(), keep_all(connectivity), {}, &stats);
      expect_same_blobs(got, opencv_blobs(img, 128, connectivity));
      EXPECT_EQ(stats.pixels_examined, static_cast<long>(img.width) * img.height);
      EXPECT_EQ(stats.components, static_cast<long>(got.size()));
      EXPECT_EQ(stats.bright_pixels, cv::countNonZero(as_mat(img) >= 128));
    }
  }
}

// Random binary images near the percolation threshold: large components
// with many label merges (U shapes, spirals, diagonal chains).
TEST(BlobSearch, MatchesOpenCvOnDenseRandomImages) {
  std::mt19937 rng(102);
  for (double p : {0.1, 0.3, 0.45, 0.6, 0.9}) {
    for (auto [w, h] : {std::pair{333, 217}, std::pair{64, 64}, std::pair{1, 100}, std::pair{100, 1},
                        std::pair{129, 3}, std::pair{1, 1}}) {
      TestImage img(w, h, 0, /*padding=*/3);
      std::bernoulli_distribution bright(p);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) img.at(x, y) = bright(rng) ? 128 + rng() % 128 : rng() % 128;
      for (int connectivity : {8, 4}) {
        SCOPED_TRACE(::testing::Message() << "p " << p << " " << w << "x" << h << " connectivity " << connectivity);
        expect_same_blobs(find_blobs(img.view(), keep_all(connectivity)), opencv_blobs(img, 128, connectivity));
      }
    }
  }
}

// Runs that start and end on the 16- and 64-pixel block boundaries of the
// scan, fill whole rows, or end at the row's end.
TEST(BlobSearch, RunsAcrossScanBlockBoundaries) {
  TestImage img(200, 12, 0);
  const std::vector<std::pair<int, int>> runs{{0, 64},  {63, 65},  {127, 129}, {15, 17},
                                              {64, 65}, {130, 200}, {0, 200},  {191, 192}};
  for (std::size_t i = 0; i < runs.size(); ++i) {
    for (int x = runs[i].first; x < runs[i].second; ++x) img.at(x, static_cast<int>(i)) = 255;
  }
  img.at(199, 10) = 255;  // the last pixel
  img.at(0, 11) = 255;
  for (int connectivity : {8, 4}) {
    expect_same_blobs(find_blobs(img.view(), keep_all(connectivity)), opencv_blobs(img, 128, connectivity));
  }
  // Threshold 0 makes every pixel bright: one blob, the whole image.
  BlobSearchOptions all = keep_all(8);
  all.threshold = 0;
  const std::vector<Blob> one = find_blobs(img.view(), all);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].area_px, 200 * 12);
  EXPECT_DOUBLE_EQ(one[0].cx_px, 99.5);
}

// The dark skip runs through row padding; bright padding bytes must not
// make blobs (nor hide any).
TEST(BlobSearch, BrightRowPaddingIsIgnored) {
  std::mt19937 rng(104);
  for (int padding : {1, 13, 200}) {
    TestImage img(300, 90, 255, padding);  // padding stays 255
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x) img.at(x, y) = 20;
    attention_testing::render_ball(img, 296, 45, 8);  // cut by the right edge, next to the padding
    attention_testing::render_ball(img, 3, 20, 6);
    img.at(299, 89) = 255;  // the last pixel
    for (int connectivity : {8, 4}) {
      expect_same_blobs(find_blobs(img.view(), keep_all(connectivity)), opencv_blobs(img, 128, connectivity));
    }
  }
}

TEST(BlobSearch, SkippedRectanglesAreNotRead) {
  std::mt19937 rng(103);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  TestImage img(640, 480);
  attention_testing::fill_noise(img, 30.0, 10.0, rng);
  for (int k = 0; k < 30; ++k) attention_testing::render_ball(img, u(rng) * 640, u(rng) * 480, 4 + 20 * u(rng));
  const std::vector<PixelRect> skip{{100, 100, 200, 180}, {150, 150, 260, 300}, {600, -10, 700, 50}, {0, 400, 64, 480}};
  SearchStats stats;
  const std::vector<Blob> got = find_blobs(img.view(), keep_all(8), skip, &stats);
  // The reference sees the skipped pixels as dark.
  TestImage blanked = img;
  cv::Mat mask(480, 640, CV_8UC1, cv::Scalar(0));
  for (const PixelRect& r : skip) {
    attention_testing::paint_rect(blanked, r, 0);
    const PixelRect c = r.intersect(PixelRect{0, 0, 640, 480});
    mask(cv::Rect(c.x0, c.y0, c.width(), c.height())).setTo(255);
  }
  expect_same_blobs(got, opencv_blobs(blanked, 128, 8));
  EXPECT_EQ(stats.pixels_examined, 640L * 480 - cv::countNonZero(mask));
}

TEST(BlobSearch, AreaFilterAndMaxBlobsKeepTheLargestInRasterOrder) {
  TestImage img(400, 100);
  // Ten squares of side 2..11 (areas 4..121), left to right.
  for (int i = 0; i < 10; ++i) attention_testing::paint_rect(img, PixelRect{10 + 38 * i, 20, 12 + 39 * i, 22 + i}, 255);
  BlobSearchOptions o;
  o.min_area_px = 10;
  o.max_area_px = 100;
  SearchStats stats;
  std::vector<Blob> b = find_blobs(img.view(), o, {}, &stats);
  EXPECT_EQ(stats.components, 10);
  for (const Blob& x : b) EXPECT_TRUE(x.area_px >= 10 && x.area_px <= 100) << x.area_px;
  EXPECT_EQ(stats.rejected_by_area, 10 - static_cast<long>(b.size()));
  o = BlobSearchOptions{};
  o.max_blobs = 4;
  b = find_blobs(img.view(), o, {}, &stats);
  ASSERT_EQ(b.size(), 4u);
  EXPECT_EQ(stats.dropped_over_max, 6);
  for (std::size_t i = 1; i < b.size(); ++i) EXPECT_LT(b[i - 1].bbox.x0, b[i].bbox.x0);  // raster order
  EXPECT_EQ(b[0].bbox.x0, 10 + 38 * 6);  // the four largest
}

TEST(BlobSearch, ScratchIsReusedWithoutChangingResults) {
  const attention_testing::StereoScene scene = attention_testing::make_stereo_scene(7);
  BlobSearchScratch scratch;
  std::vector<Blob> a, b;
  find_blobs(scene.image[0].view(), BlobSearchOptions{}, {}, scratch, a);
  find_blobs(scene.image[1].view(), BlobSearchOptions{}, {}, scratch, b);
  find_blobs(scene.image[0].view(), BlobSearchOptions{}, {}, scratch, b);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].cx_px, b[i].cx_px);
  expect_same_blobs(a, opencv_blobs(scene.image[0], 128, 8));
}

TEST(BlobSearch, InvalidOptionsThrowNamingTheOption) {
  BlobSearchOptions o;
  o.connectivity = 6;
  TestImage img(10, 10);
  try {
    find_blobs(img.view(), o);
    FAIL() << "accepted connectivity 6";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "find_blobs: blob search option connectivity = 6 is invalid: must be 4 or 8");
  }
  EXPECT_TRUE(find_blobs(ImageView{}, BlobSearchOptions{}).empty());
}

}  // namespace
}  // namespace vigil
