#include "convoy/run/tick_csv.hpp"

#include <iomanip>
#include <stdexcept>

namespace convoy::run {

TickCsvWriter::TickCsvWriter(const std::filesystem::path& path) : path_(path), out_(path) {
  if (!out_) throw std::runtime_error("cannot open " + path.string() + " for writing");
  out_ << "t_s,robot_id,role,leader_id,x_m,y_m,theta_rad,"
          "ref1,ref2,ref3,e1,e2,e3,tau1_nm,tau2_nm,tau3_nm,z_hat1,z_hat2,z_hat3,"
          "e_hat2_1,e_hat2_2,e_hat2_3,saturated,status\n";
  out_ << std::setprecision(10);
}

void TickCsvWriter::OnRobotTick(const domain::RobotTick& s) {
  out_ << s.t_s << ',' << s.robot_id << ',' << ToString(s.role) << ',' << s.leader_id;
  for (const control::Vec3* v : {&s.q, &s.reference, &s.error, &s.tau_nm, &s.z_hat, &s.e_hat2}) {
    out_ << ',' << (*v)[0] << ',' << (*v)[1] << ',' << (*v)[2];
  }
  out_ << ',' << (s.saturated ? 1 : 0) << ',' << domain::StepStatusText(s.status) << '\n';
}

void TickCsvWriter::Flush() {
  out_.flush();
  if (!out_) throw std::runtime_error("error writing " + path_.string());
}

}  // namespace convoy::run
