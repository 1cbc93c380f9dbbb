// Writes a small run record for the Python reader's test:
//   convoy_record_sample_writer FILE TICKS [--cut BYTES]
// a Header (2 robots), TICKS Tick records, two Events and a Footer; with --cut, the last BYTES
// bytes are cut off afterwards (a killed run).
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>

#include "convoy/record/record_io.hpp"

int main(int argc, char** argv) {
  namespace pb = convoy::record::proto;
  if (argc != 3 && argc != 5) {
    std::cerr << "usage: " << argv[0] << " FILE TICKS [--cut BYTES]\n";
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
