#include "convoy/convert/record.hpp"

namespace convoy::convert {

namespace pb = record::proto;

pb::Role ToProto(domain::Role role) {
  switch (role) {
    case domain::Role::kLeader:
      return pb::ROLE_LEADER;
    case domain::Role::kFollower:
      return pb::ROLE_FOLLOWER;
    case domain::Role::kOut:
      return pb::ROLE_OUT;
  }
  return pb::ROLE_UNSPECIFIED;
}

std::optional<domain::Role> FromProto(pb::Role role) {
  switch (role) {
    case pb::ROLE_LEADER:
      return domain::Role::kLeader;
    case pb::ROLE_FOLLOWER:
      return domain::Role::kFollower;
    case pb::ROLE_OUT:
      return domain::Role::kOut;
    default:  // ROLE_UNSPECIFIED, and values of a newer schema
      return std::nullopt;
  }
}

pb::StepStatus ToProto(std::optional<control::StepStatus> status) {
  if (!status) return pb::STEP_STATUS_UNSPECIFIED;
  switch (*status) {
    case control::StepStatus::kOk:
      return pb::STEP_OK;
    case control::StepStatus::kInvalidMeasurement:
      return pb::STEP_INVALID_MEASUREMENT;
    case control::StepStatus::kDegenerateGeometry:
      return pb::STEP_DEGENERATE_GEOMETRY;
    case control::StepStatus::kStepMismatch:
      return pb::STEP_STEP_MISMATCH;
  }
  return pb::STEP_STATUS_UNSPECIFIED;
}

bool FromProto(pb::StepStatus value, std::optional<control::StepStatus>& status) {
  switch (value) {
    case pb::STEP_STATUS_UNSPECIFIED:
      status.reset();
      return true;
    case pb::STEP_OK:
      status = control::StepStatus::kOk;
      return true;
    case pb::STEP_INVALID_MEASUREMENT:
      status = control::StepStatus::kInvalidMeasurement;
      return true;
    case pb::STEP_DEGENERATE_GEOMETRY:
      status = control::StepStatus::kDegenerateGeometry;
      return true;
    case pb::STEP_STEP_MISMATCH:
      status = control::StepStatus::kStepMismatch;
      return true;
    default:  // values of a newer schema
      return false;
  }
}

void ToProto(const domain::RobotTick& s, pb::RobotTick* out) {
  out->set_robot_id(s.robot_id);
  out->set_role(ToProto(s.role));
  out->set_leader_id(s.leader_id);
  out->set_x_m(s.q.x());
  out->set_y_m(s.q.y());
  out->set_theta_rad(s.q.z());
  out->set_ref1(s.reference.x());
  out->set_ref2(s.reference.y());
  out->set_ref3(s.reference.z());
  out->set_error1(s.error.x());
  out->set_error2(s.error.y());
  out->set_error3(s.error.z());
  out->set_tau1_nm(s.tau_nm.x());
  out->set_tau2_nm(s.tau_nm.y());
  out->set_tau3_nm(s.tau_nm.z());
  out->set_z_hat1(s.z_hat.x());
  out->set_z_hat2(s.z_hat.y());
  out->set_z_hat3(s.z_hat.z());
  out->set_e_hat2_1(s.e_hat2.x());
  out->set_e_hat2_2(s.e_hat2.y());
  out->set_e_hat2_3(s.e_hat2.z());
  out->set_saturated(s.saturated);
  out->set_step_status(ToProto(s.status));
}

std::optional<domain::RobotTick> FromProto(const pb::RobotTick& r, double t_s) {
  const std::optional<domain::Role> role = FromProto(r.role());
  std::optional<control::StepStatus> status;
  if (!role || !FromProto(r.step_status(), status)) return std::nullopt;
  domain::RobotTick s;
  s.t_s = t_s;
  s.robot_id = r.robot_id();
  s.role = *role;
  s.leader_id = r.leader_id();
  s.q = {r.x_m(), r.y_m(), r.theta_rad()};
  s.reference = {r.ref1(), r.ref2(), r.ref3()};
  s.error = {r.error1(), r.error2(), r.error3()};
  s.tau_nm = {r.tau1_nm(), r.tau2_nm(), r.tau3_nm()};
  s.z_hat = {r.z_hat1(), r.z_hat2(), r.z_hat3()};
  s.e_hat2 = {r.e_hat2_1(), r.e_hat2_2(), r.e_hat2_3()};
  s.saturated = r.saturated();
  s.status = status;
  return s;
}

void ToProto(const domain::RunEvent& event, pb::Event* out) {
  out->set_t_s(event.t_s);
  out->set_kind(domain::ToString(event.kind));
  out->set_robot_id(event.robot_id);
  out->set_detail(event.detail);
}

}  // namespace convoy::convert
