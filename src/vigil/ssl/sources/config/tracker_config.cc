#include "vigil/ssl/sources/config/tracker_config.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <map>
#include <stdexcept>
#include <type_traits>

namespace vigil {
namespace {

void flatten(const YAML::Node& node, const std::string& prefix, std::map<std::string, YAML::Node>& out) {
  if (node.IsMap()) {
    for (const auto& kv : node)
      flatten(kv.second, prefix.empty() ? kv.first.as<std::string>() : prefix + "." + kv.first.as<std::string>(), out);
  } else {
    out[prefix] = node;
  }
}

}  // namespace

TrackerOptions load_tracker_options(const std::string& path, TrackerOptions o) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error("config " + path + ": " + e.what());
  }
  if (root.IsDefined() && !root.IsNull() && !root.IsMap())
    throw std::runtime_error("config " + path + ": not a YAML map of tracker options (`vigil config` prints one)");
  std::map<std::string, YAML::Node> values;
  if (root.IsDefined() && !root.IsNull()) flatten(root, "", values);
  visit_options(o, [&](const char* name, auto& value) {
    const auto it = values.find(name);
    if (it == values.end()) return;
    try {
      value = it->second.as<std::remove_reference_t<decltype(value)>>();
    } catch (const YAML::Exception&) {
      throw std::runtime_error("config " + path + ": " + name + " = '" + it->second.Scalar() + "' has the wrong type");
    }
    values.erase(it);
  });
  if (!values.empty()) throw std::runtime_error("config " + path + ": unknown option '" + values.begin()->first + "'");
  std::string error;
  if (!o.IsValid(&error)) throw std::runtime_error("config " + path + ": " + error);
  return o;
}

std::string tracker_options_yaml(const TrackerOptions& options) {
  TrackerOptions copy = options;
  YAML::Emitter out;
  out << YAML::BeginMap;
  visit_options(copy, [&](const char* name, auto& value) {
    out << YAML::Key << name << YAML::Value;
    // Doubles in their shortest form that reads back to the same number
    // (0.05, not yaml-cpp's 0.050000000000000003).
    if constexpr (std::is_floating_point_v<std::decay_t<decltype(value)>>)
      out << fmt::format("{}", value);
    else
      out << value;
  });
  out << YAML::EndMap;
  return out.c_str();
}

}  // namespace vigil
