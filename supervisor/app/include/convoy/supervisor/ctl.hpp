#pragma once
// `convoy ctl`: a client of a running convoy's supervisor, over DDS. Each function creates its
// own participant on `domain_id`, does its job and returns a process exit code; human-readable
// output goes to `out`.
//
//   CtlList          waits (up to 4 * listen_s) for a status or assignment writer to be matched,
//                    listens listen_s to AgentStatus and Assignment and prints one row per robot:
//                    id, role, leader, epoch (the supervisor's assignment), mode, alive/lost
//                    (status seen within the deadline and liveliness not lost), last tick, |e|,
//                    rejected sample counts (nan/inf/range/stale). 0, or 1 if nothing was seen.
//   CtlSetFormation  COMMAND_SET_FORMATION,
//   CtlRemove        COMMAND_REMOVE_ROBOT (the robot stays out until reinserted),
//   CtlReinsert      COMMAND_REINSERT_ROBOT:
//                    each waits (up to 4 * listen_s, for discovery and again for the answer) for
//                    the supervisor's "command" or "command_rejected" event of its request, then
//                    for the resulting assignment epoch, and prints the changed assignments;
//                    then for each changed robot's status to report that epoch in force.
//                    0 if accepted and applied (a robot whose agent reports nothing cannot
//                    confirm: said, not failed), 1 if rejected, no answer, or a robot reports
//                    another epoch (e.g. one forged by another participant on plain DDS).
//
// Command line (AddCtlCommand):
//   convoy ctl [--domain N | --scenario FILE] [--profiles-file PATH]
//              [--participant-profile NAME] [--discovery-server HOST:PORT] [--listen-s S]
//              <command>
//     list
//     remove ROBOT
//     reinsert ROBOT
//     set-formation ROBOT --d-m D --alpha-rad A [--theta-rad T]
//                   [--amplitude-{d-m,alpha-rad,theta-rad} X] [--omega-{d,alpha,theta}-rad-s X]
//                   [--phase-{d,alpha,theta}-rad X]
// Wiring into a main():
//   int ctl_exit_code = 0;
//   convoy::supervisor::AddCtlCommand(app, ctl_exit_code);
//   CLI11_PARSE(app, argc, argv);
//   if (app.got_subcommand("ctl")) return ctl_exit_code;
#include <CLI/CLI.hpp>
#include <cstdint>
#include <ostream>
#include <string>

#include "convoy/control/trajectory.hpp"

namespace convoy::supervisor {

struct CtlOptions {
  std::uint32_t domain_id = 0;
  std::string profiles_file;        // empty: dds::ResolveProfilesFile()
  std::string participant_profile;  // empty: convoy_default
  std::string discovery_server;     // "host:port": a discovery-server client; empty: the profile's
  std::string keystore;  // DDS Security keystore (`convoy security init`); empty: plain DDS
  bool host_local_user_data = false;  // --host-local (dds::ParticipantConfig)
  double listen_s = 1.5;
};

int CtlList(const CtlOptions& options, std::ostream& out);
int CtlSetFormation(const CtlOptions& options, int robot_id,
                    const control::FormationReference& reference, std::ostream& out);
int CtlRemove(const CtlOptions& options, int robot_id, std::ostream& out);
int CtlReinsert(const CtlOptions& options, int robot_id, std::ostream& out);

// Adds the `ctl` subcommand (and its list / remove / reinsert / set-formation subcommands) to
// `parent`. The chosen command runs from CLI11's callbacks during parsing, writes to std::cout
// (errors to std::cerr) and stores its exit code in `exit_code` (2 for bad input, e.g. an
// unreadable --scenario). `exit_code` must outlive the parse. Returns the `ctl` subcommand.
CLI::App* AddCtlCommand(CLI::App& parent, int& exit_code);

}  // namespace convoy::supervisor
