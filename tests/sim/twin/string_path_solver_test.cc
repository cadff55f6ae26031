#include "pettwin/sim/string_path_solver.h"

#include <gtest/gtest.h>

#include <Eigen/Core>

#include <cmath>
#include <random>

namespace pettwin::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// One string from a fixed point S through a circular aperture (radius r, centre at the origin,
// normal z) to a point H on a mocap body: the shortest-path problem with a closed form.
constexpr double kRadius = 1e-3;

std::string ApertureMjcf() {
  return R"(<mujoco>
  <option jacobian="dense"><flag contact="disable" gravity="disable"/></option>
  <worldbody>
    <site name="S" pos="0.004 0.001 0.020"/>
    <body name="aperture">
      <inertial pos="0 0 0" mass="1e-5" diaginertia="1e-12 1e-12 1e-12"/>
      <joint name="ax" type="slide" axis="1 0 0"/>
      <joint name="ay" type="slide" axis="0 1 0"/>
      <site name="P"/>
    </body>
    <body name="target" mocap="true"><site name="H"/></body>
  </worldbody>
  <tendon><spatial name="string"><site site="S"/><site site="P"/><site site="H"/></spatial></tendon>
</mujoco>)";
}

// Independent closed form: straight if the segment S-H crosses the aperture's plane inside the
// disc, else the best point on the rim, found by golden-section search on the (convex there)
// rim angle after a coarse scan.
double ShortestThroughAperture(const Eigen::Vector3d& S, const Eigen::Vector3d& H) {
  const double t = S.z() / (S.z() - H.z());
  const Eigen::Vector3d crossing = S + t * (H - S);
  if (crossing.head<2>().norm() <= kRadius) return (H - S).norm();
  const auto length = [&](double angle) {
    const Eigen::Vector3d P(kRadius * std::cos(angle), kRadius * std::sin(angle), 0);
    return (P - S).norm() + (H - P).norm();
  };
  double best = 0;
  for (int k = 0; k < 3600; ++k) {
    if (length(2 * kPi * k / 3600) < length(best)) best = 2 * kPi * k / 3600;
  }
  double a = best - 2 * kPi / 3600;
  double b = best + 2 * kPi / 3600;
  const double golden = (std::sqrt(5.0) - 1) / 2;
  for (int k = 0; k < 100; ++k) {
    const double c = b - golden * (b - a);
    const double d = a + golden * (b - a);
    if (length(c) < length(d)) {
      b = d;
    } else {
      a = c;
    }
  }
  return length(0.5 * (a + b));
}

TEST(StringPathSolver, MatchesTheShortestPathThroughACircularAperture) {
  const ModelPtr model = CompileMjcf(ApertureMjcf(), "aperture.xml");
  const DataPtr data = MakeData(model.get());
  const StringPathSolver solver(model.get(), {"string"}, {{"aperture", kRadius}}, {});
  const Eigen::Vector3d S(0.004, 0.001, 0.020);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> lateral(-0.03, 0.03);
  std::uniform_real_distribution<double> depth(-0.05, -0.01);
  int on_rim = 0;
  for (int k = 0; k < 500; ++k) {
    const Eigen::Vector3d H(lateral(rng), lateral(rng), depth(rng));
    for (int c = 0; c < 3; ++c) data->mocap_pos[c] = H[c];
    const auto result = solver.Solve(data.get());
    ASSERT_TRUE(result.converged) << k;
    const double expected = ShortestThroughAperture(S, H);
    EXPECT_NEAR(data->ten_length[0], expected, 1e-9) << "H = " << H.transpose();
    on_rim += (expected > (H - S).norm() + 1e-9);
    EXPECT_LE(std::hypot(data->qpos[0], data->qpos[1]), kRadius * (1 + 1e-12));
  }
  EXPECT_GT(on_rim, 300);  // most cases bend at the rim; the rest pass straight through
}

TEST(StringPathSolver, StraightThroughTheApertureIsTheStraightLine) {
  const ModelPtr model = CompileMjcf(ApertureMjcf(), "aperture.xml");
  const DataPtr data = MakeData(model.get());
  const StringPathSolver solver(model.get(), {"string"}, {{"aperture", kRadius}}, {});
  // H on the line from S through a point 0.3 mm off the aperture centre.
  const Eigen::Vector3d S(0.004, 0.001, 0.020);
  const Eigen::Vector3d through(0.0003, 0, 0);
  const Eigen::Vector3d H = S + 2.5 * (through - S);
  for (int c = 0; c < 3; ++c) data->mocap_pos[c] = H[c];
  ASSERT_TRUE(solver.Solve(data.get()).converged);
  EXPECT_NEAR(data->ten_length[0], (H - S).norm(), 1e-12);
  EXPECT_NEAR(data->qpos[0], 0.0003, 1e-9);
  EXPECT_NEAR(data->qpos[1], 0.0, 1e-9);
}

TEST(StringPathSolver, RefusesASliderWithoutClearance) {
  const ModelPtr model = CompileMjcf(ApertureMjcf(), "aperture.xml");
  EXPECT_THROW(StringPathSolver(model.get(), {"string"}, {}, {}), MujocoError);
  EXPECT_THROW(StringPathSolver(model.get(), {"rope"}, {{"aperture", kRadius}}, {}), MujocoError);
}

TEST(CompileMjcf, ReportsModelErrorsWithTheName) {
  try {
    CompileMjcf("<mujoco><worldbody><body><geom type=\"sphere\"/></body></worldbody>",
                "broken.xml");
    FAIL() << "expected an error";
  } catch (const MujocoError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.xml"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace pettwin::sim
