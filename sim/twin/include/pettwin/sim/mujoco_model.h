#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace pettwin::sim {

// A MuJoCo error or a model that does not compile. MuJoCo's own handler would print and wait for
// Enter; ours throws this instead.
class MujocoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

// Makes MuJoCo's errors and warnings throw MujocoError; its own handlers print, write
// MUJOCO_LOG.TXT and (for errors) wait for Enter. Idempotent.
void InstallErrorHandlers();

// Compiles MJCF text; `name` labels it in error messages. Throws MujocoError.
ModelPtr CompileMjcf(const std::string& mjcf, const std::string& name);

// Fresh data for `model`, after installing the throwing error handlers.
DataPtr MakeData(const mjModel* model);

// MuJoCo object id by name, or MujocoError naming what is missing.
int RequireId(const mjModel* model, mjtObj type, const std::string& name);

// Throws MujocoError if MuJoCo raised any warning on `data` (MuJoCo's test fixture treats every
// engine warning as a failure; so do we).
void ThrowOnWarnings(const mjData* data);

}  // namespace pettwin::sim
