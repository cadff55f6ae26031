#include <gtest/gtest.h>

#include "cli_runner.h"
#include "pettwin/sim/mujoco_model.h"

namespace pettwin::app {
namespace {

using testing::ReadText;
using testing::RunPettwin;
using testing::TempDir;

TEST(ModelCommand, ShippedModelIsTheGeneratedDrawing) {
  // models/rig.xml is what `pettwin model --out models/rig.xml` writes; regenerate it when the
  // rig file or the model changes.
  const auto result = RunPettwin({"model"});
  ASSERT_EQ(result.exit_code, kExitOk) << result.err;
  EXPECT_EQ(result.out, ReadText(PETTWIN_MODELS_DIR "/rig.xml"));
  const sim::ModelPtr model = sim::CompileMjcf(result.out, "rig.xml");
  EXPECT_EQ(model->ntendon, 6);
}

TEST(ModelCommand, AsBuiltDiffersFromTheDrawingAndFollowsTheSeed) {
  TempDir dir;
  const auto a = dir.path() / "a.xml";
  const auto b = dir.path() / "b.xml";
  ASSERT_EQ(RunPettwin({"model", "--as-built", "--out", a.string()}).exit_code, kExitOk);
  ASSERT_EQ(RunPettwin({"model", "--as-built", "--set", "seed=5", "--out", b.string()}).exit_code,
            kExitOk);
  EXPECT_NE(ReadText(a), ReadText(PETTWIN_MODELS_DIR "/rig.xml"));
  EXPECT_NE(ReadText(a), ReadText(b));
  EXPECT_NO_THROW(sim::CompileMjcf(ReadText(b), "b.xml"));
}

}  // namespace
}  // namespace pettwin::app
