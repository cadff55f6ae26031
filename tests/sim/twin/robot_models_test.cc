// The UR3 and UR5 MJCF models against the standard Denavit-Hartenberg chain they were written
// from (docs/robots.md, hw/ur_kinematics.h): the flange site must sit where the DH product puts
// frame 6.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "pettwin/hw/ur_kinematics.h"
#include "pettwin/sim/mujoco_model.h"

namespace pettwin::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct DhTable {
  const char* file;
  hw::UrModel model;
  double tcp_from_flange_m;
};

constexpr DhTable kUr3 = {"ur3.xml", hw::UrModel::kUr3, 0.15};
constexpr DhTable kUr5 = {"ur5.xml", hw::UrModel::kUr5, 0.0};

Eigen::Isometry3d SitePose(const mjModel* model, const mjData* data, const char* name) {
  const int id = RequireId(model, mjOBJ_SITE, name);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Map<const Eigen::Vector3d>(data->site_xpos + 3 * id);
  X.linear() =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(data->site_xmat + 9 * id);
  return X;
}

std::string ReadModel(const char* file) {
  std::ifstream in(std::string(PETTWIN_MODELS_DIR) + "/" + file);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

class RobotModel : public ::testing::TestWithParam<DhTable> {};

TEST_P(RobotModel, FlangeSiteMatchesTheDhChainAtRandomJointAngles) {
  const DhTable& dh = GetParam();
  const std::string mjcf = ReadModel(dh.file);
  ASSERT_FALSE(mjcf.empty()) << dh.file;
  const ModelPtr model = CompileMjcf(mjcf, dh.file);
  ASSERT_EQ(model->nq, 6);
  ASSERT_EQ(model->nu, 6);
  const DataPtr data = MakeData(model.get());
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  for (int trial = 0; trial < 50; ++trial) {
    hw::UrJoints q;
    for (int i = 0; i < 6; ++i) q[i] = data->qpos[i] = angle(rng);
    mj_kinematics(model.get(), data.get());
    ThrowOnWarnings(data.get());
    const Eigen::Isometry3d expected = hw::UrForward(hw::Ur(dh.model), q);
    const Eigen::Isometry3d flange = SitePose(model.get(), data.get(), "flange");
    EXPECT_LT((flange.translation() - expected.translation()).norm(), 1e-9) << "trial " << trial;
    EXPECT_LT((flange.linear() - expected.linear()).norm(), 1e-9) << "trial " << trial;
    const Eigen::Isometry3d tcp = SitePose(model.get(), data.get(), "tcp");
    const Eigen::Vector3d tcp_expected = expected * Eigen::Vector3d(0, 0, dh.tcp_from_flange_m);
    EXPECT_LT((tcp.translation() - tcp_expected).norm(), 1e-9) << "trial " << trial;
  }
}

TEST_P(RobotModel, HasJointLimitsAndSpeedLimits) {
  const DhTable& dh = GetParam();
  const ModelPtr model = CompileMjcf(ReadModel(dh.file), dh.file);
  // Shoulder to wrist 2 are limited to +-360 deg on both arms.
  for (int j = 0; j < 5; ++j) {
    EXPECT_TRUE(model->jnt_limited[j]) << "joint " << j;
    EXPECT_NEAR(model->jnt_range[2 * j + 1], 2 * kPi, 1e-12);
  }
  const int speeds = RequireId(model.get(), mjOBJ_NUMERIC, "max_joint_speed_rad_s");
  ASSERT_EQ(model->numeric_size[speeds], 6);
  for (int j = 0; j < 6; ++j) {
    EXPECT_GE(model->numeric_data[model->numeric_adr[speeds] + j], kPi - 1e-5);
  }
}

INSTANTIATE_TEST_SUITE_P(Arms, RobotModel, ::testing::Values(kUr3, kUr5),
                         [](const auto& param_info) {
                           return std::string(param_info.param.file).substr(0, 3);
                         });

}  // namespace
}  // namespace pettwin::sim
