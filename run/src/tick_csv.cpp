#include "convoy/run/tick_csv.hpp"

#include <cstdio>
#include <string_view>

namespace convoy::run {

TickCsvWriter::TickCsvWriter(const std::filesystem::path& path) : file_(path) {
  file_.Write(
      "t_s,robot_id,role,leader_id,x_m,y_m,theta_rad,"
      "ref1,ref2,ref3,e1,e2,e3,tau1_nm,tau2_nm,tau3_nm,z_hat1,z_hat2,z_hat3,"
      "e_hat2_1,e_hat2_2,e_hat2_3,saturated,status\n");
}

void TickCsvWriter::OnRobotTick(const domain::RobotTick& s) {
  if (!file_.ok()) return;
  // 10 significant digits (%.10g), as an ostream with setprecision(10) writes them.
  char row[1024];
  int used = std::snprintf(row, sizeof row, "%.10g,%d,%s,%d", s.t_s, s.robot_id, ToString(s.role),
                           s.leader_id);
  for (const control::Vec3* v : {&s.q, &s.reference, &s.error, &s.tau_nm, &s.z_hat, &s.e_hat2}) {
    used += std::snprintf(row + used, sizeof row - static_cast<std::size_t>(used),
                          ",%.10g,%.10g,%.10g", (*v)[0], (*v)[1], (*v)[2]);
  }
  used += std::snprintf(row + used, sizeof row - static_cast<std::size_t>(used), ",%d,%s\n",
                        s.saturated ? 1 : 0, domain::StepStatusText(s.status));
  file_.Write(std::string_view(row, static_cast<std::size_t>(used)));
}

void TickCsvWriter::OnFinish(const RunSummary&) {
  file_.Close();
  file_.ThrowIfFailed();
}

void TickCsvWriter::Flush() {
  file_.Flush();
  file_.ThrowIfFailed();
}

}  // namespace convoy::run
