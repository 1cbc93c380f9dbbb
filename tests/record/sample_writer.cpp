// Writes a small run record for the Python reader's test:
//   convoy_record_sample_writer FILE TICKS [--cut BYTES]
// a Header (2 robots), TICKS Tick records, two Events and a Footer; with --cut, the last BYTES
// bytes are cut off afterwards (a killed run).
//   convoy_record_sample_writer FILE --live
// FILE and its MCAP twin (run::RunRecordWriter) written as a run would be, until killed: the
// Header, "ready" on stdout, then a Tick every 5 ms whose t_s is the wall time since the start.
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>

#include <chrono>
#include <thread>

#include "convoy/record/mcap_record.hpp"
#include "convoy/record/record_io.hpp"

namespace {

int WriteUntilKilled(const std::filesystem::path& path) {
  namespace pb = convoy::record::proto;
  const auto start = std::chrono::steady_clock::now();
  convoy::record::RunRecordWriter writer(path);
  pb::Record r;
  r.mutable_header()->set_scenario_name("live");
  r.mutable_header()->set_step_s(0.005);
  writer.Write(r);
  std::cout << "ready" << std::endl;
  for (std::int64_t k = 0;; ++k) {
    r.Clear();
    r.mutable_tick()->set_tick(k);
    r.mutable_tick()->set_t_s(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    pb::RobotTick* robot = r.mutable_tick()->add_robots();
    robot->set_robot_id(1);
    robot->set_x_m(0.01 * static_cast<double>(k));
    writer.Write(r);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

}  // namespace

int main(int argc, char** argv) {
  namespace pb = convoy::record::proto;
  if (argc == 3 && std::string(argv[2]) == "--live") {
    try {
      return WriteUntilKilled(argv[1]);
    } catch (const std::exception& error) {
      std::cerr << error.what() << "\n";
      return 1;
    }
  }
  if (argc != 3 && argc != 5) {
    std::cerr << "usage: " << argv[0] << " FILE TICKS [--cut BYTES] | FILE --live\n";
    return 2;
  }
  const std::filesystem::path path = argv[1];
  const int ticks = std::atoi(argv[2]);
  try {
    convoy::record::RecordWriter writer(path);
    pb::Record r;
    pb::Header* h = r.mutable_header();
    h->set_scenario_name("sample");
    h->set_scenario_path("sample.pbtxt");
    h->set_scenario_text("name: \"sample\"\n");
    h->set_controller("adrc");
    h->set_plant("model");
    h->set_mode("sim");
    h->set_convoy_version(convoy::record::ConvoyVersion());
    h->set_step_s(0.01);
    h->set_duration_s(0.01 * ticks);
    for (int id = 1; id <= 2; ++id) {
      pb::RobotInfo* info = h->add_robots();
      info->set_id(id);
      info->set_leader_id(id - 1);
      info->set_role(id == 1 ? pb::ROLE_LEADER : pb::ROLE_FOLLOWER);
    }
    writer.Write(r);
    for (int k = 0; k < ticks; ++k) {
      r.Clear();
      pb::Tick* t = r.mutable_tick();
      t->set_tick(k);
      t->set_t_s(0.01 * k);
      for (int id = 1; id <= 2; ++id) {
        // Robot 2 misses every 10th tick, so the per-robot counts differ.
        if (id == 2 && k % 10 == 9) continue;
        pb::RobotTick* rt = t->add_robots();
        rt->set_robot_id(id);
        rt->set_role(id == 1 ? pb::ROLE_LEADER : pb::ROLE_FOLLOWER);
        rt->set_leader_id(id - 1);
        rt->set_x_m(0.01 * k);
        rt->set_tau1_nm(0.5 * id);
        rt->set_step_status(pb::STEP_OK);
      }
      writer.Write(r);
      if (k == ticks / 2) {
        r.Clear();
        pb::Event* e = r.mutable_event();
        e->set_t_s(0.01 * k);
        e->set_kind("robot_lost");
        e->set_robot_id(2);
        e->set_detail("scripted");
        writer.Write(r);
      }
    }
    r.Clear();
    r.mutable_event()->set_kind("robot_rejoined");
    r.mutable_event()->set_robot_id(2);
    r.mutable_event()->set_t_s(0.01 * ticks);
    writer.Write(r);
    r.Clear();
    r.mutable_footer()->set_ticks(ticks);
    r.mutable_footer()->set_wall_s(0.5);
    writer.Write(r);
    writer.Close();
    if (argc == 5) {
      const auto cut = static_cast<std::uintmax_t>(std::atoll(argv[4]));
      std::filesystem::resize_file(path, std::filesystem::file_size(path) - cut);
    }
  } catch (const std::exception& error) {
    std::cerr << error.what() << "\n";
    return 1;
  }
  return 0;
}
