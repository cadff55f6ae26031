#include "pettwin/sim/ur3_error_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace pettwin::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Isometry3d Reference() {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0.3, -0.1, 0.25);
  X.linear() = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return X;
}

TEST(Ur3ErrorModel, FitRecoversAKnownScaleAndIgnoresAnOffset) {
  std::vector<double> commanded;
  std::vector<double> measured;
  for (int i = -10; i <= 10; ++i) {
    commanded.push_back(i);
    measured.push_back(0.98 * i + 0.004);
  }
  EXPECT_NEAR(FitScaleError(commanded, measured), -0.02, 1e-12);
  EXPECT_THROW(FitScaleError(std::vector<double>{1.0}, std::vector<double>{1.0}),
               std::invalid_argument);
  EXPECT_THROW(FitScaleError(std::vector<double>{1.0, 1.0}, std::vector<double>{1.0, 2.0}),
               std::invalid_argument);
}

// The table is transcribed into the model; this reads the reference beside the repository and
// checks the transcription, skipping where ../shared is absent.
TEST(Ur3ErrorModel, DialFitMatchesThePublishedTable) {
  const std::filesystem::path facts = std::filesystem::path(PETTWIN_SHARED_DATA_DIR) / ".." / ".." /
                                      "reference" / "system-facts.md";
  std::ifstream in(facts);
  if (!in) GTEST_SKIP() << "no " << facts << " (../shared is not here)";
  std::stringstream text;
  text << in.rdbuf();
  std::vector<double> robot;
  std::vector<double> dial;
  const std::string s = text.str();
  const std::regex row(R"(\|\s*(robot|dial) mm\s*((\|\s*-?[0-9.]+\s*)+)\|)");
  for (auto it = std::sregex_iterator(s.begin(), s.end(), row); it != std::sregex_iterator();
       ++it) {
    std::vector<double>& values = (*it)[1] == "robot" ? robot : dial;
    std::stringstream cells((*it)[2].str());
    std::string cell;
    while (std::getline(cells, cell, '|')) {
      if (cell.find_first_not_of(" ") != std::string::npos) values.push_back(std::stod(cell));
    }
  }
  ASSERT_EQ(robot.size(), 21u);
  ASSERT_EQ(dial.size(), 21u);
  EXPECT_NEAR(Ur3DialScaleError(), FitScaleError(robot, dial), 1e-12);
  EXPECT_NEAR(Ur3DialScaleError(), -0.0135, 5e-5);
}

TEST(Ur3ErrorModel, ScalesDisplacementsFromTheReference) {
  Ur3ErrorParams params;
  params.scale_error = -0.0135;
  Ur3ErrorModel model(params, Reference());
  EXPECT_TRUE(model.MoveTo(Reference()).isApprox(Reference(), 1e-15));
  Eigen::Isometry3d commanded = Reference();
  commanded.translation() += Eigen::Vector3d(0.010, 0, -0.004);
  const Eigen::Isometry3d truth = model.MoveTo(commanded);
  EXPECT_NEAR((truth.translation() - Reference().translation()).x(), 0.010 * (1 - 0.0135), 1e-15);
  EXPECT_NEAR((truth.translation() - Reference().translation()).z(), -0.004 * (1 - 0.0135), 1e-15);
  EXPECT_TRUE(truth.linear().isApprox(commanded.linear(), 1e-15));
}

TEST(Ur3ErrorModel, TcpOffsetErrorTurnsToolRotationsIntoTranslation) {
  Ur3ErrorParams params;
  params.tcp_offset_error_m = 0.002;
  Ur3ErrorModel model(params, Reference());
  const Eigen::Isometry3d at_reference = model.MoveTo(Reference());
  const double angle = 10 * kPi / 180;
  const Eigen::Isometry3d tilted =
      model.MoveTo(Reference() * Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitX()));
  // The constant part is what registration absorbs; a tool-x rotation moves the true centre by
  // the chord the 2 mm lever sweeps.
  const double moved = (tilted.translation() - at_reference.translation()).norm();
  EXPECT_NEAR(moved, 2 * 0.002 * std::sin(angle / 2), 1e-12);
  const Eigen::Isometry3d spun =
      model.MoveTo(Reference() * Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR((spun.translation() - at_reference.translation()).norm(), 0, 1e-15);
}

TEST(Ur3ErrorModel, RepeatabilityIsBoundedAndSeeded) {
  Ur3ErrorParams params;
  params.repeatability_m = 3e-5;
  params.seed = 7;
  Ur3ErrorModel a(params, Reference());
  Ur3ErrorModel b(params, Reference());
  double largest = 0;
  bool moved = false;
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector3d da = a.MoveTo(Reference()).translation() - Reference().translation();
    const Eigen::Vector3d db = b.MoveTo(Reference()).translation() - Reference().translation();
    EXPECT_EQ(da, db);
    largest = std::max(largest, da.cwiseAbs().maxCoeff());
    moved = moved || da.norm() > 0;
  }
  EXPECT_TRUE(moved);
  EXPECT_LE(largest, 3e-5);
  EXPECT_GT(largest, 2.5e-5);
}

TEST(Ur3ErrorModel, RefusesBadParameters) {
  Ur3ErrorParams params;
  params.repeatability_m = -1e-5;
  std::string why;
  EXPECT_FALSE(params.Valid(&why));
  EXPECT_NE(why.find("repeatability_m"), std::string::npos);
  EXPECT_THROW(Ur3ErrorModel(params, Reference()), std::invalid_argument);
  params = Ur3ErrorParams{};
  params.scale_error = std::nan("");
  EXPECT_FALSE(params.Valid(nullptr));
}

}  // namespace
}  // namespace pettwin::sim
