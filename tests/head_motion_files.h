#pragma once

#include <fmt/format.h>

#include <Eigen/Core>
#include <string>
#include <vector>

namespace pettwin::testing {

// A small OpenSim-style TRC file: the five header lines, a blank line, then one line per frame
// with a trailing tab, values in `units`. frames[i][k] is marker k at frame i.
struct TrcFile {
  std::vector<std::string> markers;
  std::vector<std::vector<Eigen::Vector3d>> frames;
  std::string units = "mm";
  double rate_hz = 100;
  std::string eol = "\n";
};

inline std::string TrcText(const TrcFile& trc) {
  std::string text = "PathFileType\t4\t(X/Y/Z)\ttest.trc" + trc.eol;
  text +=
      "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\t"
      "OrigNumFrames" +
      trc.eol;
  text += fmt::format("{:.2f}\t{:.2f}\t{}\t{}\t{}\t{:.2f}\t1\t{}", trc.rate_hz, trc.rate_hz,
                      trc.frames.size(), trc.markers.size(), trc.units, trc.rate_hz,
                      trc.frames.size()) +
          trc.eol;
  text += "Frame#\tTime";
  std::string coordinates = "\t";
  for (std::size_t k = 0; k < trc.markers.size(); ++k) {
    text += "\t" + trc.markers[k] + "\t\t";
    coordinates += fmt::format("\tX{0}\tY{0}\tZ{0}", k + 1);
  }
  text += trc.eol + coordinates + trc.eol + trc.eol;
  for (std::size_t i = 0; i < trc.frames.size(); ++i) {
    text += fmt::format("{}\t{:.6f}", i + 1, static_cast<double>(i) / trc.rate_hz);
    for (const Eigen::Vector3d& p : trc.frames[i]) {
      text += fmt::format("\t{:.6f}\t{:.6f}\t{:.6f}", p.x(), p.y(), p.z());
    }
    text += "\t" + trc.eol;
  }
  return text;
}

// An OpenSim head (R.Temple, L.Temple, Top.Head) at rest in lab mm, Y up, facing +X, stepping
// `step_mm` forward per frame.
inline TrcFile OpenSimHeadTrc(int frames, double step_mm = 10) {
  TrcFile trc;
  trc.markers = {"R.Sacral", "R.Temple", "L.Temple", "Top.Head"};
  for (int i = 0; i < frames; ++i) {
    const Eigen::Vector3d shift(step_mm * i, 0, 0);
    trc.frames.push_back(
        {Eigen::Vector3d(0, 1000, 50) + shift, Eigen::Vector3d(0, 1600, 70) + shift,
         Eigen::Vector3d(0, 1600, -70) + shift, Eigen::Vector3d(0, 1700, 0) + shift});
  }
  return trc;
}

}  // namespace pettwin::testing
