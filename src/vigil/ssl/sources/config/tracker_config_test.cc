#include "vigil/ssl/sources/config/tracker_config.h"

#include "vigil/core/testing/shared_data.h"

#include <gtest/gtest.h>

#include <fstream>
#include <initializer_list>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace vigil {
namespace {

// Writes text to a fresh file in this test's temporary folder.
std::string write_config(const std::string& name, const std::string& text) {
  const std::string path = (vigil::testing::temp_dir("tracker_config") / name).string();
  std::ofstream(path) << text;
  return path;
}

// The message of the runtime_error that loading `text` throws ("" if none).
std::string load_error(const std::string& name, const std::string& text) {
  try {
    load_tracker_options(write_config(name, text));
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

// Loading `text` fails with a message that names the file and contains
// every one of `parts`.
void expect_error_mentions(const std::string& name, const std::string& text, std::initializer_list<const char*> parts) {
  const std::string e = load_error(name, text);
  ASSERT_FALSE(e.empty()) << name << " loaded without error";
  EXPECT_NE(e.find(name), std::string::npos) << e;
  for (const char* part : parts) EXPECT_NE(e.find(part), std::string::npos) << "'" << part << "' not in: " << e;
}

// Every option by its dotted name, as a double (bools and ints convert).
std::vector<std::pair<std::string, double>> all_options(TrackerOptions o) {
  std::vector<std::pair<std::string, double>> out;
  visit_options(o, [&](const char* name, auto& value) { out.emplace_back(name, static_cast<double>(value)); });
  return out;
}

TEST(TrackerConfig, PrintsEachNumberInItsShortestForm) {
  // `vigil config` printed 0.050000000000000003; the shortest form that
  // reads back to the same double is what a user should see.
  const std::string yaml = tracker_options_yaml(TrackerOptions{});
  EXPECT_NE(yaml.find("accel_sigma_m_s2: 0.05\n"), std::string::npos) << yaml;
  EXPECT_EQ(yaml.find("000000000"), std::string::npos) << yaml;
  EXPECT_EQ(yaml.find("999999999"), std::string::npos) << yaml;
}

TEST(TrackerConfig, NestedAndDottedKeysOverrideDefaults) {
  const std::string path = write_config("overrides.yaml",
                                        "ball_filter:\n"
                                        "  accel_sigma_m_s2: 1.5\n"
                                        "  measurement_sigma_m: 0.004\n"
                                        "robots.timeout_s: 2.5\n"
                                        "cameras: {min_detections_for_coverage: 12}\n"
                                        "joiner:\n"
                                        "  fuse: false\n"
                                        "history_s: 0.1\n"
                                        "learn_deceleration: no\n");
  const TrackerOptions o = load_tracker_options(path);
  EXPECT_EQ(o.ball_filter.accel_sigma_m_s2, 1.5);
  EXPECT_EQ(o.ball_filter.measurement_sigma_m, 0.004);
  EXPECT_EQ(o.robots.timeout_s, 2.5);
  EXPECT_EQ(o.cameras.min_detections_for_coverage, 12);
  EXPECT_FALSE(o.joiner.fuse);
  EXPECT_EQ(o.history_s, 0.1);
  EXPECT_FALSE(o.learn_deceleration);
  // Everything else keeps its default.
  const TrackerOptions d;
  EXPECT_EQ(o.ball_filter.init_velocity_sigma_m_s, d.ball_filter.init_velocity_sigma_m_s);
  EXPECT_EQ(o.robots.gate_distance_m, d.robots.gate_distance_m);
  EXPECT_EQ(o.cameras.alpha_per_m, d.cameras.alpha_per_m);
  EXPECT_EQ(o.max_time_jump_s, d.max_time_jump_s);
  int changed = 0;
  const auto got = all_options(o), defaults = all_options(d);
  for (std::size_t i = 0; i < got.size(); ++i) changed += got[i].second != defaults[i].second;
  EXPECT_EQ(changed, 7);
}

TEST(TrackerConfig, DeeplyNestedMapsFlattenToDottedNames) {
  // "balls: {gate_chi2: ...}" and "balls.gate_chi2" are the same option.
  const TrackerOptions o = load_tracker_options(write_config("nested.yaml", "balls:\n  gate_chi2: 9.0\n"));
  EXPECT_EQ(o.balls.gate_chi2, 9.0);
}

TEST(TrackerConfig, LoadsOverGivenDefaults) {
  TrackerOptions base;
  base.contact.restitution = 0.7;
  base.balls.seen_gain = 0.5;
  const TrackerOptions o = load_tracker_options(write_config("over.yaml", "balls.seen_gain: 0.25\n"), base);
  EXPECT_EQ(o.contact.restitution, 0.7) << "a default the file does not touch";
  EXPECT_EQ(o.balls.seen_gain, 0.25);
}

TEST(TrackerConfig, EmptyFileGivesDefaults) {
  const TrackerOptions o = load_tracker_options(write_config("empty.yaml", ""));
  EXPECT_EQ(all_options(o), all_options(TrackerOptions{}));
}

TEST(TrackerConfig, UnknownKeyNamesTheKey) {
  expect_error_mentions("typo.yaml", "ball_filter:\n  acel_sigma_m_s2: 1.0\n",
                        {"unknown option 'ball_filter.acel_sigma_m_s2'"});
  expect_error_mentions("typo2.yaml", "history_s: 0.1\nhistroy_s: 0.1\n", {"'histroy_s'"});
  // A map where a value belongs flattens to a longer, unknown name.
  expect_error_mentions("typo3.yaml", "robots:\n  timeout_s:\n    value: 1\n", {"robots.timeout_s.value"});
}

TEST(TrackerConfig, WrongTypeNamesTheKey) {
  expect_error_mentions("type.yaml", "balls.min_seen_to_become_primary: three\n",
                        {"balls.min_seen_to_become_primary", "wrong type", "three"});
  expect_error_mentions("type2.yaml", "joiner:\n  fuse: perhaps\n", {"joiner.fuse", "wrong type"});
  expect_error_mentions("type3.yaml", "cameras.min_detections_for_coverage: 2.5\n",
                        {"cameras.min_detections_for_coverage", "wrong type"});
  expect_error_mentions("type4.yaml", "history_s: [0.1, 0.2]\n", {"history_s", "wrong type"});
}

TEST(TrackerConfig, InvalidRangeNamesTheOption) {
  expect_error_mentions("range.yaml", "balls:\n  initial_score: 1.5\n", {"balls.initial_score", "(0, 1)"});
  // Relations between options are checked too.
  expect_error_mentions("range2.yaml", "history_s: 1.5\nmax_time_jump_s: 1.0\n", {"max_time_jump_s"});
}

TEST(TrackerConfig, MissingOrMalformedFileNamesThePath) {
  const std::string missing = (vigil::testing::temp_dir("tracker_config") / "absent.yaml").string();
  try {
    load_tracker_options(missing);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  expect_error_mentions("bad.yaml", "ball_filter: {accel_sigma_m_s2: 1\n", {});
}

TEST(TrackerOptionsIsValid, DefaultsAreValid) {
  std::string error = "untouched";
  EXPECT_TRUE(TrackerOptions{}.IsValid(&error));
  EXPECT_EQ(error, "untouched");
  EXPECT_TRUE(TrackerOptions{}.IsValid(nullptr));
}

TEST(TrackerOptionsIsValid, EachRuleNamesItsOption) {
  struct Case {
    const char* name;
    void (*breaks)(TrackerOptions&);
  };
  const Case cases[] = {
      {"ball_filter.measurement_sigma_m", [](TrackerOptions& o) { o.ball_filter.measurement_sigma_m = 0.0; }},
      {"ball_filter.accel_sigma_m_s2", [](TrackerOptions& o) { o.ball_filter.accel_sigma_m_s2 = -1.0; }},
      {"robot_filter.position_sigma_m", [](TrackerOptions& o) { o.robot_filter.position_sigma_m = 0.0; }},
      {"balls.initial_score", [](TrackerOptions& o) { o.balls.initial_score = 0.0; }},
      {"balls.seen_gain", [](TrackerOptions& o) { o.balls.seen_gain = 1.01; }},
      {"balls.miss_penalty", [](TrackerOptions& o) { o.balls.miss_penalty = 1.0; }},
      {"balls.gate_chi2", [](TrackerOptions& o) { o.balls.gate_chi2 = 0.0; }},
      {"history_s", [](TrackerOptions& o) { o.history_s = -0.1; }},
      {"same_instant_tolerance_s", [](TrackerOptions& o) { o.same_instant_tolerance_s = 0.01; }},
      {"max_time_jump_s", [](TrackerOptions& o) { o.max_time_jump_s = o.history_s; }},
  };
  for (const Case& c : cases) {
    TrackerOptions o;
    c.breaks(o);
    std::string error;
    EXPECT_FALSE(o.IsValid(&error)) << c.name;
    EXPECT_NE(error.find(c.name), std::string::npos) << error;
    EXPECT_FALSE(o.IsValid(nullptr)) << c.name;
  }
  // NaN fails every "must be > 0" rule.
  TrackerOptions o;
  o.ball_filter.accel_sigma_m_s2 = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(o.IsValid(nullptr));
}

TEST(TrackerConfig, YamlRoundTripsThroughLoad) {
  // Every option changed from its default to a value with many digits, so
  // that a lossy printout would show.
  TrackerOptions o;
  int i = 0;
  visit_options(o, [&](const char*, auto& value) {
    using T = std::remove_reference_t<decltype(value)>;
    ++i;
    if constexpr (std::is_same_v<T, bool>) {
      value = !value;
    } else if constexpr (std::is_integral_v<T>) {
      value += i;
    } else {
      value *= 1.0 + 1e-3 * i / 3.0;  // e.g. 0.6 -> 0.6002000000000001
    }
  });
  o.max_time_jump_s = 2.123456789012345;  // keep IsValid() happy
  ASSERT_TRUE(o.IsValid(nullptr));
  const std::string yaml = tracker_options_yaml(o);
  const TrackerOptions back = load_tracker_options(write_config("roundtrip.yaml", yaml));
  const auto want = all_options(o), got = all_options(back);
  ASSERT_EQ(want.size(), got.size());
  for (std::size_t k = 0; k < want.size(); ++k) {
    EXPECT_EQ(got[k].first, want[k].first);
    EXPECT_EQ(got[k].second, want[k].second) << want[k].first << " printed as:\n" << yaml;
  }
  // And the printout of the loaded options is the same text.
  EXPECT_EQ(tracker_options_yaml(back), yaml);
}

TEST(TrackerConfig, YamlNamesEveryOptionOnce) {
  const std::string yaml = tracker_options_yaml(TrackerOptions{});
  for (const auto& [name, value] : all_options(TrackerOptions{})) {
    const std::string key = name + ":";
    const auto at = yaml.find(key);
    ASSERT_NE(at, std::string::npos) << name;
    EXPECT_EQ(yaml.find("\n" + key, at + 1), std::string::npos) << name << " twice";
  }
}

}  // namespace
}  // namespace vigil
