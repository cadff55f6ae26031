#pragma once

// The one place units are converted. The code is SI inside (m, rad, s); millimetres, degrees
// and milliseconds appear only at the edges (files, reports, options), through these.

namespace pettwin::common {

inline constexpr double kPi = 3.14159265358979323846;

inline constexpr double kMPerMm = 1e-3;
inline constexpr double kMmPerM = 1e3;
inline constexpr double kRadPerDeg = kPi / 180;
inline constexpr double kDegPerRad = 180 / kPi;
inline constexpr double kStandardGravityM_S2 = 9.80665;  // 1 g, as accelerometers give it

constexpr double MmToM(double mm) { return mm * kMPerMm; }
constexpr double MToMm(double m) { return m * kMmPerM; }
constexpr double DegToRad(double deg) { return deg * kRadPerDeg; }
constexpr double RadToDeg(double rad) { return rad * kDegPerRad; }
constexpr double MsToS(double ms) { return ms * 1e-3; }
constexpr double SToMs(double s) { return s * 1e3; }
constexpr double UsToS(double us) { return us * 1e-6; }
constexpr double GToMS2(double g) { return g * kStandardGravityM_S2; }

}  // namespace pettwin::common
