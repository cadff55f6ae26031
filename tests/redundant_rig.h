#pragma once

#include <array>
#include <string>
#include <vector>

#include "test_rig.h"

namespace pettwin::testing {

// The published rig with redundant strings: string 7 on the ring at 180 deg (mid-way between
// strings 3 and 4) and string 8 opposite at 0 deg (between 6 and 1), each on the attachment
// rings' radii with the published strings' 12.8 deg twist, so it has their length and leaves
// the ring 44 deg from its axis as they do. A test fixture, not a designed geometry. `strings` is 7
// or 8; `channels`, one per added string, is the channel map (the 7-string fixture skips channel 6
// so the map is not the identity).
inline estimator::RigGeometry RedundantRig(int strings, std::vector<int> channels) {
  const estimator::RigGeometry nominal = NominalRig();
  std::vector<estimator::StringAttachment> attachments = nominal.strings;
  const std::array<std::array<double, 6>, 2> added = {{
      {-130.66, 0.0, 73.67, -114.78, 26.08, 42.06},
      {130.66, 0.0, 73.67, 114.78, -26.08, 42.06},
  }};
  for (int k = 0; k < strings - 6; ++k) {
    const auto& p = added[static_cast<std::size_t>(k)];
    estimator::StringAttachment s;
    s.id = 7 + k;
    s.channel = channels[static_cast<std::size_t>(k)];
    s.p_ring_B = Eigen::Vector3d(p[0], p[1], p[2]) * 1e-3;
    s.p_helmet_H = Eigen::Vector3d(p[3], p[4], p[5]) * 1e-3;
    attachments.push_back(s);
  }
  return estimator::MakeRigGeometry(std::to_string(strings) + "_string", attachments);
}

inline estimator::RigGeometry SevenStringRig() { return RedundantRig(7, {7}); }
inline estimator::RigGeometry EightStringRig() { return RedundantRig(8, {6, 7}); }

}  // namespace pettwin::testing
