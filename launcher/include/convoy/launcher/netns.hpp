#pragma once
// `convoy launch --hosts netns`: each host of the scenario in its own network namespace on this
// machine, joined by veth links into one switch (a Linux bridge in a namespace of its own), with
// addresses from one test subnet per launch, and the network faults as nft rules inside the
// host namespaces. The rehearsal of a multi-machine run (`--host NAME`).
//
//   launcher (root namespace) ── up0 ─┐
//   convoy-<pid>-base   eth0 ── p-base ┤ br0 in convoy-<pid>-switch
//   convoy-<pid>-r1     eth0 ── p-r1   ┘
//
// Names carry the launcher's pid, so that a later launch or `convoy clean` can tell the
// namespaces of a dead launcher (pid gone, or not a convoy process) from those of a live one,
// and never touches a namespace whose name does not start with "convoy-". Subnet:
// 10.213.<domain>.0/24 (domains are unique per host while claimed): the base station gets .1,
// the other hosts .2, .3, ... in file order, the launcher's uplink .254. The launcher stays in
// the root namespace as an observer: fault rules never drop its traffic.
#include <sys/types.h>

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "convoy/scenario/scenario.hpp"

namespace convoy::launcher {

inline constexpr char kNetnsPrefix[] = "convoy-";

struct NetnsHost {
  std::string name;     // the scenario's host name
  std::string netns;    // convoy-<pid>-<name>
  std::string address;  // 10.213.<domain>.<n>
  std::string port;     // its switch port, p-<name>
  bool base_station = false;
};

struct NetnsLayout {
  std::string switch_netns;      // convoy-<pid>-switch
  std::string uplink;            // the launcher's interface in the root namespace, cvl<pid>
  std::string launcher_address;  // 10.213.<domain>.254
  std::string subnet;            // 10.213.<domain>.0/24
  std::vector<NetnsHost> hosts;  // in the scenario's order

  const NetnsHost& Host(const std::string& name) const;  // throws std::out_of_range
  const NetnsHost& BaseStation() const;
};

// Pure: the names and addresses of launcher `pid`'s network on DDS domain `domain_id` for the
// scenario's hosts (which must not be empty; the base station first in address order).
NetnsLayout MakeNetnsLayout(pid_t pid, std::uint32_t domain_id,
                            const std::vector<scenario::HostConfig>& hosts);

// The nft rule sets of the faults, one table per kind in a host's namespace. Pure (tested):
// the text `nft -f -` is given.
// Partition: drop everything between this host and `cut_off_from` (addresses), both ways.
std::string PartitionRules(const std::vector<std::string>& cut_off_from);
// Loss: drop `percent` of the packets coming in on eth0, except from the launcher.
std::string LossRules(double percent, const std::string& launcher_address);

// The namespaces, links and addresses of one launch, created by Create() and removed by the
// destructor (and by CleanStaleNetworks() if the launcher was SIGKILLed).
class NetnsNetwork {
 public:
  explicit NetnsNetwork(NetnsLayout layout) : layout_(std::move(layout)) {}
  ~NetnsNetwork();
  NetnsNetwork(const NetnsNetwork&) = delete;
  NetnsNetwork& operator=(const NetnsNetwork&) = delete;

  // False with *error (the failing command and its output) if any step fails; what was made
  // is removed again.
  bool Create(std::string* error);
  // Removes everything Create() made; idempotent.
  void Destroy();

  // Network faults (false with *error if nft failed).
  bool Partition(const std::vector<std::string>& hosts, std::string* error);
  bool Heal(const std::vector<std::string>& hosts, std::string* error);
  // Empty hosts: every host.
  bool StartLoss(const std::vector<std::string>& hosts, double percent, std::string* error);
  bool EndLoss(const std::vector<std::string>& hosts, std::string* error);

  const NetnsLayout& layout() const { return layout_; }
  // /run/netns/<name>: what a child joins (setns) before its exec.
  static std::string NetnsPath(const std::string& netns);

 private:
  NetnsLayout layout_;
  bool created_ = false;
};

// Removes the namespaces (killing the processes still in them) of convoy launchers that are no
// longer alive; reports each removal on `report`. Returns how many were removed.
int CleanStaleNetworks(std::ostream& report);

// Root, and `ip` and `nft` present: empty; otherwise what is missing, in words.
std::string NetnsPrerequisites();

}  // namespace convoy::launcher
