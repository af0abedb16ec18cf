// SI everywhere inside vigil. SSL-Vision speaks millimetres; convert exactly
// once, at the protobuf boundary, with these.
#pragma once

namespace vigil {

constexpr double kMmPerM = 1000.0;
inline constexpr double mm_to_m(double x_mm) { return x_mm / kMmPerM; }
inline constexpr double m_to_mm(double x_m) { return x_m * kMmPerM; }

constexpr double kPi = 3.14159265358979323846;
constexpr double kGravity_m_s2 = 9.81;

}  // namespace vigil
