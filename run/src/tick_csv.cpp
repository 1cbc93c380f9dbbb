#include "convoy/run/tick_csv.hpp"

#include <algorithm>
#include <charconv>
#include <cstddef>
#include <string_view>

namespace convoy::run {

TickCsvWriter::TickCsvWriter(const std::filesystem::path& path) : file_(path) {
  file_.Write(
      "t_s,robot_id,role,leader_id,x_m,y_m,theta_rad,"
      "ref1,ref2,ref3,e1,e2,e3,tau1_nm,tau2_nm,tau3_nm,z_hat1,z_hat2,z_hat3,"
      "e_hat2_1,e_hat2_2,e_hat2_3,saturated,status\n");
}

namespace {

// A row of ticks.csv, built in place (the plant writes one per robot and tick, on its loop).
class Row {
 public:
  // `value` with 10 significant digits: std::to_chars with a precision is printf's %.10g in the
  // "C" locale, by definition, and several times faster than snprintf for doubles.
  void Number(double value) {
    Comma();
    end_ = std::to_chars(end_, Last(), value, std::chars_format::general, 10).ptr;
  }
  void Number(int value) {
    Comma();
    end_ = std::to_chars(end_, Last(), value).ptr;
  }
  void Text(std::string_view text) {
    Comma();
    const std::size_t n = std::min(text.size(), static_cast<std::size_t>(Last() - end_));
    end_ = std::copy_n(text.data(), n, end_);
  }
  std::string_view Line() {
    *end_++ = '\n';  // Last() keeps one byte for it
    return {row_, static_cast<std::size_t>(end_ - row_)};
  }

 private:
  void Comma() {
    if (end_ != row_ && end_ < Last()) *end_++ = ',';
  }
  char* Last() { return row_ + sizeof row_ - 1; }

  char row_[1024];
  char* end_ = row_;
};

}  // namespace

void TickCsvWriter::OnRobotTick(const domain::RobotTick& s) {
  if (!file_.ok()) return;
  Row row;
  row.Number(s.t_s);
  row.Number(s.robot_id);
  row.Text(ToString(s.role));
  row.Number(s.leader_id);
  for (const control::Vec3* v : {&s.q, &s.reference, &s.error, &s.tau_nm, &s.z_hat, &s.e_hat2}) {
    for (int i = 0; i < 3; ++i) row.Number((*v)[i]);
  }
  row.Number(s.saturated ? 1 : 0);
  row.Text(domain::StepStatusText(s.status));
  file_.Write(row.Line());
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
