#include "convoy/run/run_summary.hpp"

#include <cmath>
#include <cstdio>
#include <iomanip>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "convoy/run/output_file.hpp"

namespace convoy::run {

std::string JsonString(std::string_view text) {
  std::string out = "\"";
  for (char c : text) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buffer[8];
          std::snprintf(buffer, sizeof buffer, "\\u%04x", c);
          out += buffer;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

namespace {

std::string JsonNumber(double value) {
  if (!std::isfinite(value)) return "null";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

std::string JsonNumber(const std::optional<double>& value) {
  return value ? JsonNumber(*value) : "null";
}

std::string Cell(const std::optional<double>& value, int precision, bool scientific) {
  if (!value) return "-";
  std::ostringstream s;
  if (scientific)
    s << std::scientific;
  else
    s << std::fixed;
  s << std::setprecision(precision) << *value;
  return s.str();
}

}  // namespace

std::string SummaryJson(const RunSummary& summary) {
  std::ostringstream j;
  j << "{\n";
  j << "  \"scenario\": " << JsonString(summary.scenario) << ",\n";
  j << "  \"mode\": " << JsonString(summary.mode) << ",\n";
  j << "  \"plant\": " << JsonString(summary.plant) << ",\n";
  j << "  \"controller\": " << JsonString(summary.controller) << ",\n";
  j << "  \"robots\": " << summary.robots << ",\n";
  j << "  \"duration_s\": " << JsonNumber(summary.duration_s) << ",\n";
  j << "  \"ticks\": " << summary.ticks << ",\n";
  j << "  \"wall_s\": " << JsonNumber(summary.wall_s) << ",\n";
  j << "  \"per_robot\": [";
  for (std::size_t i = 0; i < summary.per_robot.size(); ++i) {
    const RobotSummary& r = summary.per_robot[i];
    j << (i ? ",\n" : "\n") << "    {\"id\": " << r.id
      << ", \"role\": " << JsonString(ToString(r.role))
      << ", \"leader_id\": " << (r.leader_id ? std::to_string(*r.leader_id) : "null")
      << ", \"J_e_d\": " << JsonNumber(r.j_e_d)
      << ", \"J_e_alpha_theta\": " << JsonNumber(r.j_e_alpha_theta)
      << ", \"J_e_q\": " << JsonNumber(r.j_e_q) << ", \"J_tau\": " << JsonNumber(r.j_tau)
      << ", \"J_z_hat\": " << JsonNumber(r.j_z_hat)
      << ", \"rms_e_d_last10s_m\": " << JsonNumber(r.rms_e_d_last10s_m)
      << ", \"max_abs_e_alpha_last10s_rad\": " << JsonNumber(r.max_abs_e_alpha_last10s_rad)
      << ", \"max_abs_e_theta_last10s_rad\": " << JsonNumber(r.max_abs_e_theta_last10s_rad)
      << ", \"rms_e_q_last10s_m\": " << JsonNumber(r.rms_e_q_last10s_m)
      << ", \"saturated_fraction\": " << JsonNumber(r.saturated_fraction) << "}";
  }
  j << (summary.per_robot.empty() ? "],\n" : "\n  ],\n");
  j << "  \"events\": [";
  for (std::size_t i = 0; i < summary.events.size(); ++i) {
    const domain::RunEvent& e = summary.events[i];
    j << (i ? ",\n" : "\n") << "    {\"t_s\": " << JsonNumber(e.t_s)
      << ", \"kind\": " << JsonString(ToString(e.kind)) << ", \"robot_id\": " << e.robot_id
      << ", \"detail\": " << JsonString(e.detail) << "}";
  }
  j << (summary.events.empty() ? "],\n" : "\n  ],\n");
  j << "  \"recording\": ";
  if (!summary.recording) {
    j << "null\n";
  } else {
    const domain::RecordingSummary& r = *summary.recording;
    j << "{\"recorder\": " << JsonString(r.recorder)
      << ", \"record_path\": " << JsonString(r.record_path)
      << ", \"ticks_written\": " << r.ticks_written << ", \"total_gaps\": " << r.total_gaps()
      << ", \"gaps_per_robot\": [";
    bool first = true;
    for (const auto& [id, gaps] : r.gaps_per_robot) {
      j << (first ? "" : ", ") << "{\"id\": " << id << ", \"gaps\": " << gaps << "}";
      first = false;
    }
    j << "]}\n";
  }
  j << "}\n";
  return j.str();
}

void WriteSummaryJson(const RunSummary& summary, const std::filesystem::path& path) {
  WriteTextFile(path, SummaryJson(summary));
}

void WriteSummaryTable(const RunSummary& summary, const std::filesystem::path& path) {
  std::ostringstream table;
  PrintSummaryTable(summary, table);
  WriteTextFile(path, table.str());
}

void PrintSummaryTable(const RunSummary& summary, std::ostream& out) {
  out << summary.scenario << " (" << summary.controller << ", " << summary.plant << " plant, "
      << summary.mode << "): " << summary.robots << " robots, " << summary.duration_s << " s, "
      << summary.ticks << " ticks in " << std::fixed << std::setprecision(2) << summary.wall_s
      << " s wall\n";
  out << std::left << std::setw(6) << "robot" << std::setw(10) << "role" << std::setw(7) << "leader"
      << std::right << std::setw(11) << "J(e_d)" << std::setw(13) << "J(e_a,e_th)" << std::setw(11)
      << "J(e_q)" << std::setw(10) << "J(tau)" << std::setw(11) << "J(z_hat)" << std::setw(13)
      << "rms e_d[m]" << std::setw(13) << "max|e_a|" << std::setw(13) << "max|e_th|"
      << std::setw(13) << "rms e_q[m]" << std::setw(7) << "sat%"
      << "\n";
  for (const RobotSummary& r : summary.per_robot) {
    out << std::left << std::setw(6) << r.id << std::setw(10) << ToString(r.role) << std::setw(7)
        << (r.leader_id ? std::to_string(*r.leader_id) : "-") << std::right << std::setw(11)
        << Cell(r.j_e_d, 3, true) << std::setw(13) << Cell(r.j_e_alpha_theta, 3, true)
        << std::setw(11) << Cell(r.j_e_q, 3, true) << std::setw(10) << Cell(r.j_tau, 3, false)
        << std::setw(11) << Cell(r.j_z_hat, 1, false) << std::setw(13)
        << Cell(r.rms_e_d_last10s_m, 3, true) << std::setw(13)
        << Cell(r.max_abs_e_alpha_last10s_rad, 3, true) << std::setw(13)
        << Cell(r.max_abs_e_theta_last10s_rad, 3, true) << std::setw(13)
        << Cell(r.rms_e_q_last10s_m, 3, true) << std::setw(7)
        << Cell(100.0 * r.saturated_fraction, 1, false) << "\n";
  }
  if (summary.recording) {
    const domain::RecordingSummary& r = *summary.recording;
    out << "recorded by " << r.recorder << ": " << r.ticks_written << " ticks, " << r.total_gaps()
        << " gaps";
    if (r.total_gaps() > 0) {
      for (const auto& [id, gaps] : r.gaps_per_robot) {
        if (gaps > 0) out << "; robot " << id << ": " << gaps;
      }
    }
    out << " (" << r.record_path << ")\n";
  }
  for (const domain::RunEvent& e : summary.events) {
    out << "event t=" << std::setprecision(2) << e.t_s << " s " << ToString(e.kind) << " robot "
        << e.robot_id << (e.detail.empty() ? "" : ": " + e.detail) << "\n";
  }
}

}  // namespace convoy::run
