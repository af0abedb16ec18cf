#include "vigil/stereo/sources/rig_file.h"

#include "vigil/core/testing/shared_data.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>

#include <Eigen/Geometry>

#include <fstream>
#include <initializer_list>
#include <map>
#include <random>
#include <string>

namespace vigil {
namespace {

std::filesystem::path temp_file(const std::string& name) { return vigil::testing::temp_dir("rig_file") / name; }

std::filesystem::path write_text(const std::string& name, const std::string& text) {
  const auto path = temp_file(name);
  std::ofstream(path) << text;
  return path;
}

// One camera entry of a hand-written rig file, K as OpenCV writes it and the
// rest as plain lists. `replace` swaps a key's text (after "key: "); a key
// mapped to "" is left out.
std::string camera_entry(const std::string& name, const std::map<std::string, std::string>& replace = {}) {
  std::map<std::string, std::string> keys{
      {"name", name},
      {"width", "1280"},
      {"height", "1024"},
      {"K", "!!opencv-matrix\n      rows: 3\n      cols: 3\n      dt: d\n      data: [1100.5, 0., 640.25, 0., 1098., 511.75, 0., 0., 1.]"},
      {"D", "[-0.25, 0.1, 1.0e-3, -5.0e-4, -0.02]"},
      {"R", "[[1, 0, 0], [0, 0, -1], [0, 1, 0]]"},
      {"t", "[0.1, -0.2, 3.5]"}};
  for (const auto& [k, v] : replace) keys[k] = v;
  std::string out;
  bool first = true;
  for (const char* k : {"name", "width", "height", "K", "D", "R", "t"}) {
    if (keys[k].empty()) continue;
    out += (first ? "  - " : "    ") + std::string(k) + ": " + keys[k] + "\n";
    first = false;
  }
  return out;
}

std::string rig_text(const std::string& entries) { return "%YAML:1.0\n---\ncameras:\n" + entries; }

// Reading `text` fails with an error naming the file and every one of `parts`.
void expect_error(const std::string& file, const std::string& text, std::initializer_list<std::string> parts) {
  const auto path = write_text(file, text);
  const RigFileResult r = read_rig_file(path);
  ASSERT_FALSE(r.ok()) << file << " was accepted:\n" << text;
  EXPECT_NE(r.error.find(path.string()), std::string::npos) << r.error;
  for (const auto& part : parts) EXPECT_NE(r.error.find(part), std::string::npos) << "'" << part << "' not in: " << r.error;
}

PinholeCamera random_camera(std::mt19937& rng, const std::string& name) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  PinholeCamera c;
  c.name = name;
  c.width_px = 1280 + static_cast<int>(100 * u(rng));
  c.height_px = 1024 + static_cast<int>(100 * u(rng));
  // Values with all 17 digits significant, so that any rounding shows.
  c.K << 1100.0 + 50 * u(rng), 1e-3 * u(rng), 640.0 + 10 * u(rng), 0.0, 1100.0 + 50 * u(rng), 512.0 + 10 * u(rng),
      0.0, 0.0, 1.0;
  for (double& d : c.D) d = 0.1 * u(rng);
  c.R = Eigen::AngleAxisd(3.0 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
  c.t = Eigen::Vector3d(u(rng), u(rng), 5.0 * u(rng));
  return c;
}

TEST(RigFile, WriteThenReadIsExact) {
  std::mt19937 rng(3);
  // Names that YAML would otherwise read as numbers, booleans or structures.
  const CameraRig rig({random_camera(rng, "left"), random_camera(rng, "right cam: 2"), random_camera(rng, "[top]"),
                       random_camera(rng, "123")});
  const auto path = temp_file("round_trip.yaml");
  ASSERT_EQ(write_rig_file(path, rig), "");
  const RigFileResult r = read_rig_file(path);
  ASSERT_TRUE(r.ok()) << r.error;
  ASSERT_EQ(r.rig.size(), rig.size());
  for (int i = 0; i < rig.size(); ++i) {
    const PinholeCamera &a = rig.camera(i), &b = r.rig.camera(i);
    SCOPED_TRACE(a.name);
    EXPECT_EQ(b.name, a.name);
    EXPECT_EQ(b.width_px, a.width_px);
    EXPECT_EQ(b.height_px, a.height_px);
    for (int k = 0; k < 9; ++k) {
      EXPECT_EQ(b.K(k / 3, k % 3), a.K(k / 3, k % 3));
      EXPECT_EQ(b.R(k / 3, k % 3), a.R(k / 3, k % 3));
    }
    for (int k = 0; k < 5; ++k) EXPECT_EQ(b.D[k], a.D[k]);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(b.t[k], a.t[k]);
  }
  EXPECT_EQ(r.rig.index_of("[top]"), 2);
}

TEST(RigFile, ReadsHandWrittenListsInEitherVectorOrientation) {
  const auto path = write_text(
      "hand.yaml",
      rig_text(camera_entry("a") +
               camera_entry("b", {{"K", "[[1000, 0, 600], [0, 1001, 500], [0, 0, 1]]"},
                                  {"D", "!!opencv-matrix\n      rows: 5\n      cols: 1\n      dt: d\n      data: [0.1, 0.2, 0.3, 0.4, 0.5]"},
                                  {"t", "[[1], [2], [3]]"}})));
  const RigFileResult r = read_rig_file(path);
  ASSERT_TRUE(r.ok()) << r.error;
  ASSERT_EQ(r.rig.size(), 2);
  const PinholeCamera& a = r.rig.camera(0);
  EXPECT_EQ(a.K(0, 0), 1100.5);
  EXPECT_EQ(a.K(0, 2), 640.25);
  EXPECT_EQ(a.K(1, 2), 511.75);
  EXPECT_EQ(a.D[3], -5e-4);
  EXPECT_EQ(a.R(1, 2), -1.0);
  EXPECT_EQ(a.R(2, 1), 1.0);
  EXPECT_EQ(a.t.z(), 3.5);
  const PinholeCamera& b = r.rig.camera(1);
  EXPECT_EQ(b.K(1, 1), 1001.0);
  EXPECT_EQ(b.K(0, 2), 600.0);
  EXPECT_EQ(b.D[4], 0.5);
  EXPECT_EQ(b.t, Eigen::Vector3d(1, 2, 3));
}

TEST(RigFile, MissingOrUnparseableFileIsAnError) {
  const auto missing = temp_file("no_such_rig.yaml");
  const RigFileResult r = read_rig_file(missing);
  EXPECT_NE(r.error.find(missing.string()), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("no such file"), std::string::npos) << r.error;
  EXPECT_EQ(r.rig.size(), 0);
  expect_error("broken.yaml", "%YAML:1.0\ncameras: [ {name: a, K: [1, 2\n  : : :\n", {"cannot parse"});
  // OpenCV's YAML reader needs its header line; say so.
  expect_error("no_header.yaml", "cameras:\n  - name: a\n", {"cannot parse", "%YAML:1.0"});
  expect_error("empty.yaml", "", {"cannot parse"});
  expect_error("no_cameras.yaml", "%YAML:1.0\ncams: []\n", {"missing key 'cameras'"});
  expect_error("cameras_number.yaml", "%YAML:1.0\ncameras: 5\n", {"'cameras' is the integer 5"});
  expect_error("zero_cameras.yaml", "%YAML:1.0\ncameras: []\n", {"'cameras' is empty"});
}

// Found by rig_file_fuzz: a mangled scalar made OpenCV's parser throw a
// std::length_error past the cv::Exception handler, which ended the run, a
// mangled matrix size made it allocate 48 GB, and a 76-byte text made it
// loop forever.
// Every input of the fuzz corpus must read to a result or an error.
TEST(RigFile, EveryFuzzCorpusInputIsAResultOrAnError) {
  const std::filesystem::path corpus = std::filesystem::path(VIGIL_SOURCE_DIR) / "fuzz/corpus/rig_file_fuzz";
  ASSERT_TRUE(std::filesystem::is_directory(corpus)) << corpus;
  int files = 0;
  for (const auto& f : std::filesystem::directory_iterator(corpus)) {
    ++files;
    RigFileResult r;
    EXPECT_NO_THROW(r = read_rig_file(f.path())) << f.path();
    if (f.path().filename() == "rig.yaml") {
      // The seed: a rig `vigil sim juggle` wrote.
      EXPECT_TRUE(r.ok()) << r.error;
      EXPECT_EQ(r.rig.size(), 2);
    } else {
      // What fuzzing found: each an error that names the file.
      EXPECT_NE(r.error.find(f.path().string()), std::string::npos) << f.path() << ": " << r.error;
    }
  }
  EXPECT_GE(files, 2);
  const RigFileResult crash = read_rig_file(corpus / "crash_length_error.yaml");
  EXPECT_NE(crash.error.find("cannot parse"), std::string::npos) << crash.error;
  // Texts on which OpenCV's parser loops forever: one refused by the YAML
  // check, one that is YAML by the time limit on OpenCV's parse.
  const RigFileResult hang = read_rig_file(corpus / "parser_hang.yaml");
  EXPECT_NE(hang.error.find("cannot parse it as YAML"), std::string::npos) << hang.error;
  const auto t0 = std::chrono::steady_clock::now();
  const RigFileResult hang2 = read_rig_file(corpus / "parser_hang_2.yaml");
  EXPECT_NE(hang2.error.find("did not finish on it in 5 s"), std::string::npos) << hang2.error;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(8));
  // "rows: 3" mangled into a huge number: refused before OpenCV allocates
  // it (this file, with a byte that is not UTF-8, is now refused by the YAML
  // check already; the size check on its own is below).
  EXPECT_FALSE(read_rig_file(corpus / "huge_matrix.yaml").ok());
  expect_error("huge_k.yaml",
               rig_text(camera_entry("a", {{"K", "!!opencv-matrix\n      rows: 3000000000\n      cols: 3\n      dt: d\n"
                                                 "      data: [1., 0., 0., 0., 1., 0., 0., 0., 1.]"}})),
               {"'K' is ", ", expected 3x3"});
}

TEST(RigFile, MissingKeysNameTheCameraAndTheKey) {
  for (const char* key : {"name", "width", "height", "K", "D", "R", "t"}) {
    SCOPED_TRACE(key);
    const std::string text = rig_text(camera_entry("left") + camera_entry("right", {{key, ""}}));
    if (std::string(key) == "name") {
      expect_error(std::string("missing_") + key + ".yaml", text, {"camera 1: missing key 'name'"});
    } else {
      expect_error(std::string("missing_") + key + ".yaml", text, {"camera 1 ('right')", "missing key '" + std::string(key) + "'"});
    }
  }
}

TEST(RigFile, WrongShapesAndTypesAreNamed) {
  expect_error("k_2x3.yaml", rig_text(camera_entry("a", {{"K", "[[1, 0, 1], [0, 1, 1]]"}})), {"camera 0 ('a')", "'K' is 2x3, expected 3x3"});
  expect_error("k_flat8.yaml", rig_text(camera_entry("a", {{"K", "[1, 0, 1, 0, 1, 1, 0, 0]"}})), {"'K' is 1x8, expected 3x3"});
  expect_error("d_4.yaml", rig_text(camera_entry("a", {{"D", "[0.1, 0.2, 0.3, 0.4]"}})), {"'D' is 1x4, expected 1x5"});
  expect_error("t_3x3.yaml", rig_text(camera_entry("a", {{"t", "[[1, 0, 0], [0, 1, 0], [0, 0, 1]]"}})), {"'t' is 3x3, expected 3x1"});
  expect_error("r_ragged.yaml", rig_text(camera_entry("a", {{"R", "[[1, 0, 0], [0, 1], [0, 0, 1]]"}})), {"'R' has rows of different lengths"});
  expect_error("d_text.yaml", rig_text(camera_entry("a", {{"D", "[0.1, x, 0, 0, 0]"}})), {"'D' element 1 is the string 'x', not a number"});
  expect_error("k_string.yaml", rig_text(camera_entry("a", {{"K", "identity"}})), {"'K' is the string 'identity', expected a 3x3 matrix"});
  expect_error("k_badmap.yaml", rig_text(camera_entry("a", {{"K", "{rows: 3}"}})), {"'K' is a map but not an !!opencv-matrix"});
  expect_error("width_real.yaml", rig_text(camera_entry("a", {{"width", "1280.5"}})), {"'width' is the number 1280.5, expected a whole number"});
  expect_error("height_zero.yaml", rig_text(camera_entry("a", {{"height", "0"}})), {"'height' is 0 px"});
  expect_error("name_number.yaml", rig_text(camera_entry("7")), {"camera 0: 'name' is the integer 7, expected a string"});
  expect_error("entry_list.yaml", rig_text("  - [1, 2]\n"), {"camera 0 is a list of 2, expected a map"});
}

TEST(RigFile, NonFiniteNumbersAreNamed) {
  expect_error("k_nan.yaml",
               rig_text(camera_entry("a", {{"K", "!!opencv-matrix\n      rows: 3\n      cols: 3\n      dt: d\n      data: [1000., 0., .Nan, 0., 1000., 500., 0., 0., 1.]"}})),
               {"camera 0 ('a')", "'K'(0,2) is nan, not a finite number"});
  expect_error("t_inf.yaml", rig_text(camera_entry("a", {{"t", "[0, .inf, 0]"}})), {"'t'(1,0) is inf"});
  expect_error("d_nan.yaml", rig_text(camera_entry("a", {{"D", "[0, 0, 0, 0, .nan]"}})), {"'D'(0,4) is nan"});
}

TEST(RigFile, RotationMustBeOrthonormalWithDeterminantOne) {
  expect_error("r_scaled.yaml", rig_text(camera_entry("a", {{"R", "[[1.001, 0, 0], [0, 0, -1], [0, 1, 0]]"}})),
               {"'R' is not a rotation", "R^T R - I", "limit 1e-06"});
  expect_error("r_reflection.yaml", rig_text(camera_entry("a", {{"R", "[[-1, 0, 0], [0, 0, -1], [0, 1, 0]]"}})),
               {"'R' is not a rotation: det R = -1"});
  // Not a rotation at all: the transpose of a rotation is fine, a shear is not.
  expect_error("r_shear.yaml", rig_text(camera_entry("a", {{"R", "[[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]"}})), {"'R' is not a rotation"});
  // A rotation printed to 8 digits is off by about 1e-8: accepted.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  char buf[512];
  std::snprintf(buf, sizeof buf, "[%.8f, %.8f, %.8f, %.8f, %.8f, %.8f, %.8f, %.8f, %.8f]", R(0, 0), R(0, 1), R(0, 2),
                R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2));
  const RigFileResult r = read_rig_file(write_text("r_rounded.yaml", rig_text(camera_entry("a", {{"R", buf}}))));
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_LT((r.rig.camera(0).R - R).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(RigFile, CameraMatrixMustBeUpperTriangular) {
  expect_error("k_corner.yaml", rig_text(camera_entry("a", {{"K", "[1000, 0, 640, 0, 1000, 512, 0, 0, 0]"}})),
               {"'K' must be [fx s cx; 0 fy cy; 0 0 1]", "0 0 0]"});
  expect_error("k_negative.yaml", rig_text(camera_entry("a", {{"K", "[-1000, 0, 640, 0, 1000, 512, 0, 0, 1]"}})),
               {"'K' must be"});
}

TEST(RigFile, DuplicateNamesAreAnError) {
  expect_error("duplicate.yaml", rig_text(camera_entry("left") + camera_entry("right") + camera_entry("left")),
               {"cameras 0 and 2 are both named 'left'"});
}

TEST(RigFile, WriteRefusesRigsItCouldNotReadBack) {
  std::mt19937 rng(9);
  const auto path = temp_file("refused.yaml");
  EXPECT_NE(write_rig_file(path, CameraRig({random_camera(rng, "a"), random_camera(rng, "a")})).find("both named 'a'"),
            std::string::npos);
  PinholeCamera scaled = random_camera(rng, "s");
  scaled.R *= 1.01;
  EXPECT_NE(write_rig_file(path, CameraRig({scaled})).find("camera 0 ('s'): 'R' is not a rotation"), std::string::npos);
  EXPECT_NE(write_rig_file(path, CameraRig({random_camera(rng, "say \"hi\"")})).find("double quote"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(path));
  const auto nowhere = temp_file("no_such_folder") / "rig.yaml";
  const std::string e = write_rig_file(nowhere, CameraRig({random_camera(rng, "a")}));
  EXPECT_NE(e.find(nowhere.string()), std::string::npos) << e;
  EXPECT_NE(e.find("cannot create"), std::string::npos) << e;
}

}  // namespace
}  // namespace vigil
