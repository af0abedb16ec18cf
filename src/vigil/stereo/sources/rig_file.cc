#include "vigil/stereo/sources/rig_file.h"

#include <yaml-cpp/yaml.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <opencv2/core.hpp>

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

namespace vigil {
namespace {

// A rotation read from a file is accepted when R^T R is the identity and
// det R is +1 to this tolerance. Calibration tools write R to 16 digits, so
// anything worse is a hand edit, a transposed matrix or a scaled one.
constexpr double kRotationTolerance = 1e-6;
// Images larger than this on a side are a typo (or a corrupt file), not a camera.
constexpr int kMaxImageSidePx = 1 << 16;

std::string fmt_double(double v) {
  if (std::isnan(v)) return "nan";  // printf may say "-nan", which reads as a different value
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// 'key', built by appending: GCC 12 warns (-Wrestrict, a false positive) on
// "'" + std::string(key) at -O3.
std::string q(const char* key) {
  std::string s = "'";
  s += key;
  s += "'";
  return s;
}

std::string node_kind(const cv::FileNode& n) {
  if (n.isInt()) return "the integer " + std::to_string(static_cast<int>(n));
  if (n.isReal()) return "the number " + fmt_double(static_cast<double>(n));
  if (n.isString()) return "the string '" + static_cast<std::string>(n) + "'";
  if (n.isSeq()) return "a list of " + std::to_string(n.size());
  if (n.isMap()) return "a map";
  return "nothing";
}

// Reads `node` as a rows x cols matrix of doubles into `out` (row-major).
// Accepts OpenCV's !!opencv-matrix, which calibration tools write, and a
// plain list of numbers (flat, row-major, or a list of rows), which people
// write by hand. A vector (one row or one column) is accepted in either
// orientation because OpenCV's own tools store D and t both ways. Returns
// an error that names the key, empty on success.
std::string read_matrix(const cv::FileNode& node, const char* key, int rows, int cols, double* out) {
  const std::string want = std::to_string(rows) + "x" + std::to_string(cols);
  const bool vector = rows == 1 || cols == 1;
  if (node.empty() || node.isNone()) return "missing key " + q(key) + " (a " + want + " matrix)";
  std::vector<double> values;
  int got_rows = 0, got_cols = 0;
  if (node.isMap()) {
    for (const char* part : {"rows", "cols", "dt", "data"}) {
      if (node[part].empty()) {
        return q(key) + " is a map but not an !!opencv-matrix (it has no '" + part +
               "'; expected rows, cols, dt and data)";
      }
    }
    // Its size before OpenCV allocates it: a mangled "rows: 3" must not
    // become a 48 GB matrix (found by rig_file_fuzz).
    const cv::FileNode rows_node = node["rows"], cols_node = node["cols"];
    const int r = rows_node.isInt() ? static_cast<int>(rows_node) : -1;
    const int c = cols_node.isInt() ? static_cast<int>(cols_node) : -1;
    const bool fits = (r == rows && c == cols) || (vector && (r == 1 || c == 1) && r * c == rows * cols);
    if (!fits) {
      return q(key) + " is " + (r >= 0 && c >= 0 ? std::to_string(r) + "x" + std::to_string(c) : "of unreadable size") +
             ", expected " + want;
    }
    cv::Mat m;
    try {
      node >> m;
    } catch (const cv::Exception& e) {
      return q(key) + " is a map but not an !!opencv-matrix with rows, cols, dt and data (" + e.err +
             ")";
    }
    if (m.empty()) return q(key) + " is an empty matrix, expected " + want;
    if (m.channels() != 1 || m.dims != 2) {
      return q(key) + " has " + std::to_string(m.channels()) + " channels, expected one";
    }
    got_rows = m.rows;
    got_cols = m.cols;
    cv::Mat d;
    m.convertTo(d, CV_64F);
    for (int r = 0; r < d.rows; ++r)
      for (int c = 0; c < d.cols; ++c) values.push_back(d.at<double>(r, c));
  } else if (node.isSeq()) {
    const bool nested = node.size() > 0 && node[0].isSeq();
    got_rows = nested ? static_cast<int>(node.size()) : 1;
    for (int r = 0; r < got_rows; ++r) {
      const cv::FileNode row = nested ? node[r] : node;
      if (nested && !row.isSeq()) return q(key) + " row " + std::to_string(r) + " is not a list";
      if (r == 0) got_cols = static_cast<int>(row.size());
      if (static_cast<int>(row.size()) != got_cols) {
        return q(key) + " has rows of different lengths (" + std::to_string(got_cols) + " and " +
               std::to_string(row.size()) + ")";
      }
      for (int c = 0; c < got_cols; ++c) {
        const cv::FileNode e = row[c];
        if (!e.isInt() && !e.isReal()) {
          return q(key) + " element " + std::to_string(values.size()) + " is " + node_kind(e) +
                 ", not a number";
        }
        values.push_back(static_cast<double>(e));
      }
    }
    // A flat list is a row-major matrix of the expected shape if it has the
    // right number of elements.
    if (!nested && got_cols == rows * cols) {
      got_rows = rows;
      got_cols = cols;
    }
  } else {
    return q(key) + " is " + node_kind(node) + ", expected a " + want +
           " matrix (!!opencv-matrix or a list of numbers)";
  }
  const bool same = got_rows == rows && got_cols == cols;
  const bool transposed = vector && got_rows == cols && got_cols == rows;
  if (!same && !transposed) {
    return q(key) + " is " + std::to_string(got_rows) + "x" + std::to_string(got_cols) +
           ", expected " + want;
  }
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      // Element named in the expected layout, (row, col) from zero.
      return q(key) + "(" + std::to_string(i / cols) + "," + std::to_string(i % cols) + ") is " +
             fmt_double(values[i]) + ", not a finite number";
    }
    out[i] = values[i];
  }
  return {};
}

std::string read_size(const cv::FileNode& node, const char* key, int* out) {
  if (node.empty() || node.isNone()) return "missing key " + q(key) + " (image size in pixels)";
  if (!node.isInt()) return q(key) + " is " + node_kind(node) + ", expected a whole number of pixels";
  const int v = static_cast<int>(node);
  if (v <= 0 || v > kMaxImageSidePx) {
    return q(key) + " is " + std::to_string(v) + " px, expected 1 to " +
           std::to_string(kMaxImageSidePx);
  }
  *out = v;
  return {};
}

// The checks a camera must pass to be used, shared by the reader and the
// writer (so that a written file always reads back). Empty when fine.
std::string check_camera(const PinholeCamera& cam) {
  if (cam.name.empty()) return "'name' is empty";
  // OpenCV's YAML writer drops double quotes inside strings.
  if (cam.name.find('"') != std::string::npos) return "'name' contains a double quote, which FileStorage cannot keep";
  if (cam.width_px <= 0 || cam.height_px <= 0 || cam.width_px > kMaxImageSidePx || cam.height_px > kMaxImageSidePx) {
    return "image size " + std::to_string(cam.width_px) + "x" + std::to_string(cam.height_px) + " px is not valid";
  }
  if (!cam.K.allFinite() || !cam.R.allFinite() || !cam.t.allFinite()) return "K, R or t is not finite";
  for (double d : cam.D)
    if (!std::isfinite(d)) return "'D' is not finite";
  // The pinhole model inverts K as an upper-triangular matrix with unit
  // corner; anything else is a different model, not a calibration.
  const Eigen::Matrix3d& K = cam.K;
  if (K(1, 0) != 0.0 || K(2, 0) != 0.0 || K(2, 1) != 0.0 || K(2, 2) != 1.0 || !(K(0, 0) > 0.0) || !(K(1, 1) > 0.0)) {
    std::ostringstream s;
    s << "'K' must be [fx s cx; 0 fy cy; 0 0 1] with fx, fy > 0, got [" << K.format(Eigen::IOFormat(9, Eigen::DontAlignCols, " ", "; "))
      << "]";
    return s.str();
  }
  const double orth = (cam.R.transpose() * cam.R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orth > kRotationTolerance) {
    return "'R' is not a rotation: max |R^T R - I| = " + fmt_double(orth) + ", limit " +
           fmt_double(kRotationTolerance);
  }
  const double det = cam.R.determinant();
  if (std::abs(det - 1.0) > kRotationTolerance) {
    return "'R' is not a rotation: det R = " + fmt_double(det) + " (a reflection), expected +1 within " +
           fmt_double(kRotationTolerance);
  }
  return {};
}

std::string camera_label(int index, const std::string& name) {
  return "camera " + std::to_string(index) + (name.empty() ? std::string() : " ('" + name + "')");
}

// Parses one entry of `cameras`; returns an error without the file prefix.
// OpenCV 4.6's YAML parser loops forever on some malformed texts that are
// well-formed enough for yaml-cpp (found by rig_file_fuzz). The file is
// parsed first in a child process with a time limit; only a file it
// finishes on is parsed here. Rig files are read once, before any thread
// starts, so the fork is safe and its cost (a millisecond) is paid once.
bool opencv_parser_finishes(const std::filesystem::path& path, std::chrono::milliseconds limit) {
  const pid_t pid = ::fork();
  if (pid < 0) return true;  // cannot check: parse here as before
  if (pid == 0) {
    try {
      cv::FileStorage fs(path.string(), cv::FileStorage::READ);
    } catch (...) {
    }
    ::_exit(0);
  }
  const auto deadline = std::chrono::steady_clock::now() + limit;
  for (;;) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return true;
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

std::string read_camera(const cv::FileNode& node, int index, PinholeCamera* cam) {
  std::string label = camera_label(index, "");
  if (!node.isMap()) return label + " is " + node_kind(node) + ", expected a map";
  const cv::FileNode name = node["name"];
  if (name.empty() || name.isNone()) return label + ": missing key 'name'";
  if (!name.isString()) return label + ": 'name' is " + node_kind(name) + ", expected a string (quote it)";
  cam->name = static_cast<std::string>(name);
  label = camera_label(index, cam->name);
  std::string e = read_size(node["width"], "width", &cam->width_px);
  if (e.empty()) e = read_size(node["height"], "height", &cam->height_px);
  double K[9], D[5], R[9], t[3];
  if (e.empty()) e = read_matrix(node["K"], "K", 3, 3, K);
  if (e.empty()) e = read_matrix(node["D"], "D", 1, 5, D);
  if (e.empty()) e = read_matrix(node["R"], "R", 3, 3, R);
  if (e.empty()) e = read_matrix(node["t"], "t", 3, 1, t);
  if (!e.empty()) return label + ": " + e;
  for (int i = 0; i < 9; ++i) {
    cam->K(i / 3, i % 3) = K[i];
    cam->R(i / 3, i % 3) = R[i];
  }
  for (int i = 0; i < 5; ++i) cam->D[i] = D[i];
  cam->t = Eigen::Vector3d(t[0], t[1], t[2]);
  e = check_camera(*cam);
  return e.empty() ? e : label + ": " + e;
}

cv::Mat to_mat(const double* v, int rows, int cols) { return cv::Mat(rows, cols, CV_64F, const_cast<double*>(v)).clone(); }

}  // namespace

RigFileResult read_rig_file(const std::filesystem::path& path) {
  RigFileResult result;
  const std::string prefix = "rig file '" + path.string() + "': ";
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    result.error = prefix + "no such file";
    return result;
  }
  if (std::filesystem::is_directory(path, ec)) {
    result.error = prefix + "is a folder, expected a YAML file";
    return result;
  }
  // OpenCV's YAML parser loops forever on some malformed texts (a 76-byte
  // one found by rig_file_fuzz): yaml-cpp reads the text first, and only
  // well-formed YAML reaches OpenCV. OpenCV's own "%YAML:1.0" line is not
  // YAML 1.2 syntax and is left out of that check.
  {
    std::ifstream in(path, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    std::string body = text.str();
    if (body.rfind("%YAML:", 0) == 0) {
      const auto eol = body.find('\n');
      body.erase(0, eol == std::string::npos ? body.size() : eol + 1);
    }
    try {
      (void)YAML::Load(body);
    } catch (const std::exception& e) {
      result.error = prefix + "cannot parse it as YAML (" + e.what() + ")";
      return result;
    }
  }
  if (!opencv_parser_finishes(path, std::chrono::seconds(5))) {
    result.error = prefix + "cannot parse it: OpenCV's YAML parser did not finish on it in 5 s (a malformed file)";
    return result;
  }
  std::vector<PinholeCamera> cameras;
  try {
    cv::FileStorage fs(path.string(), cv::FileStorage::READ);
    if (!fs.isOpened()) {
      result.error = prefix + "cannot open it for reading";
      return result;
    }
    const cv::FileNode list = fs["cameras"];
    if (list.empty() || list.isNone()) {
      result.error = prefix + "missing key 'cameras' (a list of camera maps)";
      return result;
    }
    if (!list.isSeq()) {
      result.error = prefix + "'cameras' is " + node_kind(list) + ", expected a list of camera maps";
      return result;
    }
    if (list.size() == 0) {
      result.error = prefix + "'cameras' is empty; a rig needs at least one camera";
      return result;
    }
    for (int i = 0; i < static_cast<int>(list.size()); ++i) {
      PinholeCamera cam;
      const std::string e = read_camera(list[i], i, &cam);
      if (!e.empty()) {
        result.error = prefix + e;
        return result;
      }
      for (int j = 0; j < i; ++j) {
        if (cameras[j].name == cam.name) {
          result.error = prefix + "cameras " + std::to_string(j) + " and " + std::to_string(i) +
                         " are both named '" + cam.name + "'; names must be unique";
          return result;
        }
      }
      cameras.push_back(std::move(cam));
    }
  } catch (const cv::Exception& e) {
    // The parser throws on malformed text; OpenCV's YAML reader also insists
    // on the "%YAML:1.0" first line that its writer puts there.
    result.error = prefix + "OpenCV FileStorage cannot parse it (" + e.err +
                   "); a YAML rig file must start with the line %YAML:1.0";
    return result;
  } catch (const std::exception& e) {
    // OpenCV's parser lets some malformed texts escape as standard
    // exceptions (a std::length_error from a mangled scalar, found by
    // rig_file_fuzz): an error like any other, not the end of the run.
    result.error = prefix + "OpenCV FileStorage cannot parse it (" + e.what() + ")";
    return result;
  }
  result.rig = CameraRig(std::move(cameras));
  return result;
}

std::string write_rig_file(const std::filesystem::path& path, const CameraRig& rig) {
  const std::string prefix = "rig file '" + path.string() + "': ";
  for (int i = 0; i < rig.size(); ++i) {
    const PinholeCamera& cam = rig.camera(i);
    const std::string e = check_camera(cam);
    if (!e.empty()) return prefix + "not written: " + camera_label(i, cam.name) + ": " + e;
    for (int j = 0; j < i; ++j) {
      if (rig.camera(j).name == cam.name) {
        return prefix + "not written: cameras " + std::to_string(j) + " and " + std::to_string(i) +
               " are both named '" + cam.name + "'";
      }
    }
  }
  try {
    // FORMAT_YAML whatever the extension, so that "rig.txt" is YAML too.
    cv::FileStorage fs(path.string(), cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) return prefix + "cannot create it (does the folder exist and is it writable?)";
    fs << "cameras" << "[";
    for (const PinholeCamera& cam : rig.cameras()) {
      fs << "{";
      // write() rather than <<, which would read a leading '[' or '{' in a
      // name as the start of a structure.
      fs.write("name", cam.name);
      fs << "width" << cam.width_px << "height" << cam.height_px;
      double K[9], R[9];
      for (int i = 0; i < 9; ++i) {
        K[i] = cam.K(i / 3, i % 3);
        R[i] = cam.R(i / 3, i % 3);
      }
      // OpenCV writes doubles as %.16e: 17 significant digits, which read
      // back to the same double.
      fs << "K" << to_mat(K, 3, 3) << "D" << to_mat(cam.D.data(), 1, 5) << "R" << to_mat(R, 3, 3) << "t"
         << to_mat(cam.t.data(), 3, 1);
      fs << "}";
    }
    fs << "]";
    fs.release();
  } catch (const cv::Exception& e) {
    return prefix + "writing failed (" + e.err + ")";
  }
  return {};
}

}  // namespace vigil
