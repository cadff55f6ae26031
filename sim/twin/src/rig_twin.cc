#include "pettwin/sim/rig_twin.h"

namespace pettwin::sim {
namespace {

std::vector<std::string> TendonNames(const estimator::RigGeometry& rig) {
  std::vector<std::string> names;
  for (const auto& s : rig.strings) names.push_back(StringName(s.id));
  return names;
}

std::map<std::string, double> Clearances(const estimator::RigGeometry& rig,
                                         const ChannelParams& channel,
                                         const AsBuiltDeviations& as_built) {
  std::map<std::string, double> clearance;
  for (int i = 0; i < rig.string_count(); ++i) {
    const std::string name = StringName(rig.strings[i].id);
    const double bore = channel.bore_diameter_m + as_built.bore_m[i];
    clearance[name + "_channel_in"] = 0.5 * (bore - channel.string_diameter_m);
    clearance[name + "_channel_out"] = 0.5 * (bore - channel.string_diameter_m);
    clearance[name + "_end"] = channel.helmet_clearance_m;
  }
  return clearance;
}

void SetMocap(mjData* data, int mocap, const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond q(X.linear());
  for (int k = 0; k < 3; ++k) data->mocap_pos[3 * mocap + k] = X.translation()[k];
  data->mocap_quat[4 * mocap + 0] = q.w();
  data->mocap_quat[4 * mocap + 1] = q.x();
  data->mocap_quat[4 * mocap + 2] = q.y();
  data->mocap_quat[4 * mocap + 3] = q.z();
}

}  // namespace

RigTwin::RigTwin(const estimator::RigGeometry& nominal, const ChannelParams& channel,
                 const AsBuiltDeviations& as_built)
    : mjcf_(RigMjcf(nominal, channel, as_built)),
      model_(CompileMjcf(mjcf_, "rig.xml")),
      data_(MakeData(model_.get())),
      solver_(model_.get(), TendonNames(nominal), Clearances(nominal, channel, as_built),
              StringPathSolver::Options{.friction = channel.friction}),
      retracted_length_m_(channel.spool_distance_m + channel.plate_thickness_m) {
  ring_mocap_ = model_->body_mocapid[RequireId(model_.get(), mjOBJ_BODY, "ring")];
  helmet_mocap_ = model_->body_mocapid[RequireId(model_.get(), mjOBJ_BODY, "helmet")];
  for (const auto& s : nominal.strings) {
    const std::string name = StringName(s.id);
    tendon_ids_.push_back(RequireId(model_.get(), mjOBJ_TENDON, name));
    base_site_ids_.push_back(RequireId(model_.get(), mjOBJ_SITE, "B_" + std::to_string(s.id)));
    helmet_site_ids_.push_back(RequireId(model_.get(), mjOBJ_SITE, "H_" + std::to_string(s.id)));
    out_qpos_.push_back(model_->jnt_qposadr[RequireId(model_.get(), mjOBJ_JOINT, name + "_out_x")]);
  }
  SetPoses(Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity());
}

StringPathSolver::Result RigTwin::SetPoses(const Eigen::Isometry3d& X_world_ring,
                                           const Eigen::Isometry3d& X_ring_helmet) {
  // Unchanged poses leave the settled strings where they are: a robot's hold costs nothing.
  if (settled_ && X_world_ring.matrix() == X_world_ring_.matrix() &&
      X_ring_helmet.matrix() == X_ring_helmet_.matrix()) {
    return {.iterations = 0, .converged = true};
  }
  X_world_ring_ = X_world_ring;
  X_ring_helmet_ = X_ring_helmet;
  SetMocap(data_.get(), ring_mocap_, X_world_ring);
  SetMocap(data_.get(), helmet_mocap_, X_world_ring * X_ring_helmet);
  const StringPathSolver::Result result = solver_.Solve(data_.get());
  ThrowOnWarnings(data_.get());
  settled_ = result.converged;
  return result;
}

double RigTwin::Extension(int i) const {
  return data_->ten_length[tendon_ids_[i]] - retracted_length_m_;
}

double RigTwin::CentreToCentre(int i) const {
  const Eigen::Map<const Eigen::Vector3d> B(data_->site_xpos + 3 * base_site_ids_[i]);
  const Eigen::Map<const Eigen::Vector3d> H(data_->site_xpos + 3 * helmet_site_ids_[i]);
  return (B - H).norm();
}

Eigen::Vector2d RigTwin::ChannelOffset(int i) const {
  return {data_->qpos[out_qpos_[i]], data_->qpos[out_qpos_[i] + 1]};
}

}  // namespace pettwin::sim
