#include "pettwin/sim/rig_model.h"

#include <fmt/format.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "pettwin/common/units.h"

namespace pettwin::sim {
namespace {

// MJCF quaternion "w x y z" of a rotation matrix.
std::string Quat(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  return fmt::format("{:.12g} {:.12g} {:.12g} {:.12g}", q.w(), q.x(), q.y(), q.z());
}

std::string Vec(const Eigen::Vector3d& v) {
  return fmt::format("{:.12g} {:.12g} {:.12g}", v.x(), v.y(), v.z());
}

// The visual of an annular plate: a torus mesh asset and the geom that shows it. One mesh draws
// several times faster than the ring of capsules it replaced (docs/benchmarks.md).
struct Torus {
  std::string asset;
  std::string geom;
};

Torus TorusRing(const std::string& name, double radius, double z, double thickness,
                const std::string& rgba, int group) {
  constexpr int kAround = 48;
  constexpr int kTube = 10;
  std::string vertices;
  std::string faces;
  for (int i = 0; i < kAround; ++i) {
    const double u = 2 * common::kPi * i / kAround;
    for (int j = 0; j < kTube; ++j) {
      const double v = 2 * common::kPi * j / kTube;
      const double r = radius + thickness * std::cos(v);
      vertices += fmt::format("{}{:.5g} {:.5g} {:.5g}", vertices.empty() ? "" : " ",
                              r * std::cos(u), r * std::sin(u), z + thickness * std::sin(v));
      // Two triangles per quad, counter-clockwise seen from outside.
      const int a = i * kTube + j;
      const int b = ((i + 1) % kAround) * kTube + j;
      const int c = ((i + 1) % kAround) * kTube + (j + 1) % kTube;
      const int d = i * kTube + (j + 1) % kTube;
      faces += fmt::format("{}{} {} {} {} {} {}", faces.empty() ? "" : " ", a, b, c, a, c, d);
    }
  }
  return {fmt::format("    <mesh name=\"{}\" vertex=\"{}\" face=\"{}\"/>\n", name, vertices, faces),
          fmt::format("      <geom name=\"{}\" type=\"mesh\" mesh=\"{}\" rgba=\"{}\" group=\"{}\" "
                      "contype=\"0\" conaffinity=\"0\"/>\n",
                      name, name, rgba, group)};
}

void CheckSizes(const AsBuiltDeviations& d, int n) {
  if (static_cast<int>(d.base_m.size()) != n || static_cast<int>(d.helmet_m.size()) != n ||
      static_cast<int>(d.mount_rad.size()) != n || static_cast<int>(d.bore_m.size()) != n) {
    throw std::invalid_argument("as-built deviations: one entry per string expected");
  }
}

}  // namespace

AsBuiltDeviations AsBuiltDeviations::None(int strings) {
  AsBuiltDeviations d;
  d.base_m.assign(strings, Eigen::Vector3d::Zero());
  d.helmet_m.assign(strings, Eigen::Vector3d::Zero());
  d.mount_rad.assign(strings, Eigen::Vector2d::Zero());
  d.bore_m.assign(strings, 0.0);
  return d;
}

AsBuiltDeviations DrawAsBuilt(const AsBuiltTolerances& t, int strings, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  AsBuiltDeviations d;
  for (int i = 0; i < strings; ++i) {
    d.base_m.push_back(t.base_point_m * Eigen::Vector3d(unit(rng), unit(rng), unit(rng)));
    d.helmet_m.push_back(t.helmet_point_m * Eigen::Vector3d(unit(rng), unit(rng), unit(rng)));
    d.mount_rad.push_back(t.mount_angle_rad * Eigen::Vector2d(unit(rng), unit(rng)));
    d.bore_m.push_back(t.bore_diameter_m * unit(rng));
  }
  return d;
}

std::string StringName(int id) { return "string_" + std::to_string(id); }

std::string RigMjcf(const estimator::RigGeometry& nominal, const ChannelParams& channel,
                    const AsBuiltDeviations& as_built) {
  const int n = nominal.string_count();
  CheckSizes(as_built, n);
  std::string encoders;
  std::string eyelets;
  std::string tendons;
  for (int i = 0; i < n; ++i) {
    const auto& s = nominal.strings[i];
    const std::string name = StringName(s.id);
    const Eigen::Vector3d B = s.p_ring_B + as_built.base_m[i];
    const Eigen::Vector3d H = s.p_helmet_H + as_built.helmet_m[i];

    // Encoder frame: z along the channel axis into the encoder (the ring's +z as drawn), x
    // horizontal and pointing away from the string's side; then the mounting error.
    Eigen::Vector3d away = -(s.p_helmet_H - s.p_ring_B);
    away.z() = 0;
    away.normalize();
    Eigen::Matrix3d R;
    R.col(0) = away;
    R.col(2) = Eigen::Vector3d::UnitZ();
    R.col(1) = R.col(2).cross(R.col(0));
    R = R * Eigen::AngleAxisd(as_built.mount_rad[i].x(), Eigen::Vector3d::UnitX()) *
        Eigen::AngleAxisd(as_built.mount_rad[i].y(), Eigen::Vector3d::UnitY());

    const double t = channel.plate_thickness_m;
    const double bore = channel.bore_diameter_m + as_built.bore_m[i];
    const double clearance = 0.5 * (bore - channel.string_diameter_m);
    const Eigen::Vector3d spool(channel.spool_distance_m * std::sin(channel.encoder_tilt_rad), 0,
                                t + channel.spool_distance_m * std::cos(channel.encoder_tilt_rad));
    encoders += fmt::format(
        "    <body name=\"encoder_{0}\" pos=\"{1}\" quat=\"{2}\">\n"
        "      <site name=\"B_{0}\" size=\"0.0008\" rgba=\"1 0.2 0.2 1\" group=\"{12}\"/>\n"
        "      <geom name=\"encoder_{0}_housing\" type=\"box\" size=\"0.012 0.012 0.015\" "
        "pos=\"{3:.6g} 0 {4:.6g}\" rgba=\"0.25 0.25 0.3 1\" contype=\"0\" conaffinity=\"0\"/>\n"
        "      <site name=\"{5}_bore\" type=\"cylinder\" size=\"{6:.6g} {7:.6g}\" pos=\"0 0 "
        "{7:.6g}\" "
        "rgba=\"0.9 0.9 0.2 0.35\"/>\n"
        // The close-up: on the channel axis on the helmet side, looking into the outer face.
        "      <camera name=\"channel_{0}\" pos=\"0 0 -0.02\" xyaxes=\"-1 0 0 0 1 0\" "
        "fovy=\"15\"/>\n"
        "      <site name=\"{5}_spool\" pos=\"{8}\" size=\"0.0005\"/>\n"
        "      <body name=\"{5}_channel_in\" pos=\"0 0 {9:.12g}\">\n"
        "        <inertial pos=\"0 0 0\" mass=\"1e-5\" diaginertia=\"1e-12 1e-12 1e-12\"/>\n"
        "        <joint name=\"{5}_in_x\" type=\"slide\" axis=\"1 0 0\" range=\"{10:.12g} "
        "{11:.12g}\"/>\n"
        "        <joint name=\"{5}_in_y\" type=\"slide\" axis=\"0 1 0\" range=\"{10:.12g} "
        "{11:.12g}\"/>\n"
        "        <site name=\"{5}_in\" size=\"0.0004\"/>\n"
        "      </body>\n"
        "      <body name=\"{5}_channel_out\">\n"
        "        <inertial pos=\"0 0 0\" mass=\"1e-5\" diaginertia=\"1e-12 1e-12 1e-12\"/>\n"
        "        <joint name=\"{5}_out_x\" type=\"slide\" axis=\"1 0 0\" range=\"{10:.12g} "
        "{11:.12g}\"/>\n"
        "        <joint name=\"{5}_out_y\" type=\"slide\" axis=\"0 1 0\" range=\"{10:.12g} "
        "{11:.12g}\"/>\n"
        "        <site name=\"{5}_out\" size=\"0.0004\"/>\n"
        "      </body>\n"
        "    </body>\n",
        s.id, Vec(B), Quat(R), 0.006, t + 0.02, name, 0.5 * bore, 0.5 * t, Vec(spool), t,
        -clearance, clearance, kCloseUpHiddenGroup);
    eyelets += fmt::format(
        "    <body name=\"{0}_eyelet\" pos=\"{1}\">\n"
        "      <site name=\"H_{2}\" size=\"0.0008\" rgba=\"0.2 0.4 1 1\"/>\n"
        "      <body name=\"{0}_end\">\n"
        "        <inertial pos=\"0 0 0\" mass=\"1e-5\" diaginertia=\"1e-12 1e-12 1e-12\"/>\n"
        "        <joint name=\"{0}_end_x\" type=\"slide\" axis=\"1 0 0\" range=\"{3:.12g} "
        "{4:.12g}\"/>\n"
        "        <joint name=\"{0}_end_y\" type=\"slide\" axis=\"0 1 0\" range=\"{3:.12g} "
        "{4:.12g}\"/>\n"
        "        <site name=\"{0}_end\" size=\"0.0006\" rgba=\"0.2 0.4 1 1\"/>\n"
        "      </body>\n"
        "    </body>\n",
        name, Vec(H), s.id, -channel.helmet_clearance_m, channel.helmet_clearance_m);
    tendons += fmt::format(
        "    <spatial name=\"{0}\" width=\"0.0004\" rgba=\"0.95 0.95 0.95 1\">\n"
        "      <site site=\"{0}_spool\"/>\n      <site site=\"{0}_in\"/>\n"
        "      <site site=\"{0}_out\"/>\n      <site site=\"{0}_end\"/>\n"
        "    </spatial>\n",
        name);
  }

  double ring_radius = 0;
  double ring_z = 0;
  double helmet_radius = 0;
  double helmet_z = 0;
  for (const auto& s : nominal.strings) {
    ring_radius += s.p_ring_B.head<2>().norm() / n;
    ring_z += s.p_ring_B.z() / n;
    helmet_radius += s.p_helmet_H.head<2>().norm() / n;
    helmet_z += s.p_helmet_H.z() / n;
  }
  const Torus imaging_ring =
      TorusRing("imaging_ring", 0.150, ring_z + 0.02, 0.01, "0.6 0.65 0.7 0.5", 0);
  const Torus ring_plate =
      TorusRing("ring_plate", ring_radius, ring_z + channel.plate_thickness_m / 2, 0.004,
                "0.55 0.6 0.65 1", kCloseUpHiddenGroup);
  const Torus helmet_ring =
      TorusRing("helmet_ring", helmet_radius, helmet_z, 0.003, "0.8 0.6 0.3 1", 0);
  return fmt::format(
      "<!-- Generated by pettwin from the rig geometry '{0}' (pettwin model). Do not edit. -->\n"
      "<mujoco model=\"pettwin_rig\">\n"
      "  <compiler angle=\"radian\" autolimits=\"true\"/>\n"
      "  <option timestep=\"0.001\" jacobian=\"dense\">\n"
      "    <flag contact=\"disable\" gravity=\"disable\"/>\n"
      "  </option>\n"
      "  <visual>\n"
      "    <global offwidth=\"{6}\" offheight=\"{7}\"/>\n"
      "    <quality numslices=\"16\" numstacks=\"8\"/>\n"
      "  </visual>\n"
      "  <asset>\n{8}  </asset>\n"
      "  <worldbody>\n"
      "    <light name=\"top\" pos=\"0 0 1.0\" dir=\"0 0 -1\" diffuse=\"0.8 0.8 0.8\"/>\n"
      "    <camera name=\"overview\" pos=\"0.27 -0.27 0.22\" xyaxes=\"0.7071 0.7071 0 -0.3408 "
      "0.3408 0.8762\"/>\n"
      "    <camera name=\"side\" pos=\"0 -0.5 0.12\" xyaxes=\"1 0 0 0 0.158 0.9874\"/>\n"
      "    <body name=\"ring\" mocap=\"true\">\n"
      "{1}"
      "{2}"
      "    </body>\n"
      "    <body name=\"helmet\" mocap=\"true\">\n"
      "      <geom name=\"helmet_shell\" type=\"ellipsoid\" size=\"0.1315 0.1075 0.10\" "
      "rgba=\"0.85 0.75 0.55 0.45\" contype=\"0\" conaffinity=\"0\"/>\n"
      "      <camera name=\"follow\" mode=\"track\" pos=\"0.34 -0.2 0.09\" "
      "xyaxes=\"0.5812 0.8137 0 -0.117 0.08358 0.9896\"/>\n"
      "{3}"
      "{4}"
      "    </body>\n"
      "  </worldbody>\n"
      "  <tendon>\n{5}  </tendon>\n"
      "</mujoco>\n",
      nominal.name, imaging_ring.geom + ring_plate.geom, encoders, helmet_ring.geom, eyelets,
      tendons, kOffscreenWidth, kOffscreenHeight,
      imaging_ring.asset + ring_plate.asset + helmet_ring.asset);
}

}  // namespace pettwin::sim
