#pragma once
// The DDS options of every convoy process's command line: --domain, --profiles-file,
// --participant-profile and --discovery-server. One struct, one function that registers the
// options (with their checks) on a CLI11 app, and one ToArgs() that writes them back: the
// launcher passes a child exactly what the child's main parses.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace CLI {
class App;
}  // namespace CLI

namespace convoy::dds {

struct DdsOptions {
  // 0..domain::kMaxDdsDomainId; empty: the program's default (the scenario's dds.domain_id).
  std::optional<std::uint32_t> domain_id;
  // Fast DDS XML profiles; empty: ResolveProfilesFile()'s choice.
  std::string profiles_file;
  // A participant profile of the profiles file; empty: the program's default (the scenario's
  // dds.profile if it names one, else kDefaultParticipantProfile).
  std::string participant_profile;
  // "host:port": the participant is a client of the discovery server there (server id 0, the
  // default of fast-discovery-server), whatever discovery the profile sets. Empty: the
  // profile's discovery (Fast DDS itself turns a SIMPLE one into a client of
  // $ROS_DISCOVERY_SERVER if that is set).
  std::string discovery_server;

  // The option's domain, else `fallback` (the scenario's dds.domain_id).
  std::uint32_t DomainOr(int fallback) const;
  // The option's profile, else `fallback` if not empty (the scenario's dds.profile), else
  // kDefaultParticipantProfile.
  std::string ProfileOr(const std::string& fallback) const;

  // The options that are set, as command-line arguments (AddDdsOptions parses them back).
  std::vector<std::string> ToArgs() const;

  bool operator==(const DdsOptions&) const = default;
};

// What a program's --help says a missing --domain or --participant-profile stands for.
struct DdsOptionDefaults {
  std::string domain = "the scenario's dds.domain_id";
  std::string participant_profile = "the scenario's dds.profile if set, else convoy_default";
};

// Registers the four options on `app`, bound to `options`: --domain is checked against
// 0..kMaxDdsDomainId, --discovery-server against "host:port".
void AddDdsOptions(CLI::App& app, DdsOptions& options, const DdsOptionDefaults& defaults = {});

}  // namespace convoy::dds
