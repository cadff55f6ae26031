#include "pettwin/sim/mujoco_model.h"

#include <cstring>
#include <mutex>

namespace pettwin::sim {
namespace {

void ThrowingErrorHandler(const char* message) {
  throw MujocoError(std::string("MuJoCo: ") + message);
}

void ThrowingWarningHandler(const char* message) {
  throw MujocoError(std::string("MuJoCo warning: ") + message);
}

}  // namespace

void InstallErrorHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = ThrowingErrorHandler;
    mju_user_warning = ThrowingWarningHandler;
  });
}

ModelPtr CompileMjcf(const std::string& mjcf, const std::string& name) {
  InstallErrorHandlers();
  // MuJoCo 2.2 compiles XML from a file name; a virtual file system holds the text in memory.
  const std::string file = name.empty() ? "model.xml" : name;
  // mjVFS holds 2000 file names: too large for the stack.
  const auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), file.c_str(), static_cast<int>(mjcf.size())) != 0) {
    mj_deleteVFS(vfs.get());
    throw MujocoError(file + ": cannot hold the model in MuJoCo's virtual file system");
  }
  const int index = mj_findFileVFS(vfs.get(), file.c_str());
  std::memcpy(vfs->filedata[index], mjcf.data(), mjcf.size());
  char error[1000] = "";
  mjModel* model = nullptr;
  {
    // mj_loadXML keeps the model it parsed in global state (for mj_saveLastXML): one compile at
    // a time, so twins can be built on several threads (the paper study's Monte Carlo).
    static std::mutex compile_mutex;
    const std::lock_guard lock(compile_mutex);
    model = mj_loadXML(file.c_str(), vfs.get(), error, sizeof(error));
  }
  mj_deleteVFS(vfs.get());
  if (model == nullptr) throw MujocoError(file + ": " + error);
  return ModelPtr(model);
}

DataPtr MakeData(const mjModel* model) {
  InstallErrorHandlers();
  mjData* data = mj_makeData(model);
  if (data == nullptr) throw MujocoError("MuJoCo: cannot allocate model data");
  return DataPtr(data);
}

int RequireId(const mjModel* model, mjtObj type, const std::string& name) {
  const int id = mj_name2id(model, type, name.c_str());
  if (id < 0) throw MujocoError("model has no object named '" + name + "'");
  return id;
}

void ThrowOnWarnings(const mjData* data) {
  for (int i = 0; i < mjNWARNING; ++i) {
    if (data->warning[i].number > 0) {
      throw MujocoError("MuJoCo warning " + std::to_string(i) + " raised " +
                        std::to_string(data->warning[i].number) + " times");
    }
  }
}

}  // namespace pettwin::sim
