#pragma once
// The DDS options of every convoy process's command line: --domain, --profiles-file,
// --participant-profile, --discovery-server, --keystore and --host-local. One struct, one function
// that registers the options (with their checks) on a CLI11 app, and one ToArgs() that writes them
// back: the launcher passes a child exactly what the child's main parses.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace CLI {
class App;
class Validator;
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
  // A DDS Security keystore (`convoy security init`): the process joins secured with its own
  // identity of that keystore. Empty: plain DDS.
  std::string keystore;
  // --host-local: user data by shared memory only (dds::ParticipantConfig::host_local_user_data).
  bool host_local = false;

  // The option's domain, else `fallback` (the scenario's dds.domain_id).
  std::uint32_t DomainOr(int fallback) const;
  // The option's profile, else `fallback` if not empty (the scenario's dds.profile), else
  // kDefaultParticipantProfile.
  std::string ProfileOr(const std::string& fallback) const;

  // The options that are set, as command-line arguments (AddDdsOptions parses them back).
  std::vector<std::string> ToArgs() const;
  // The same, appended to a program's own arguments.
  void AppendArgs(std::vector<std::string>& args) const;

  // Fills a process's config (its domain_id, profiles_file, participant_profile,
  // discovery_server, keystore and host_local_user_data) from these options, the scenario's
  // dds.domain_id, dds.profile and security.keystore standing in for what they leave unset.
  template <typename Config>
  void Configure(Config& config, int scenario_domain_id, const std::string& scenario_profile,
                 const std::string& scenario_keystore) const {
    config.domain_id = DomainOr(scenario_domain_id);
    config.profiles_file = profiles_file;
    config.participant_profile = ProfileOr(scenario_profile);
    config.discovery_server = discovery_server;
    config.keystore = keystore.empty() ? scenario_keystore : keystore;
    config.host_local_user_data = host_local;
  }

  bool operator==(const DdsOptions&) const = default;
};

// What a program's --help says a missing --domain or --participant-profile stands for.
struct DdsOptionDefaults {
  std::string domain = "the scenario's dds.domain_id";
  std::string participant_profile = "the scenario's dds.profile if set, else convoy_default";
};

// Registers the six options on `app`, bound to `options`: --domain is checked against
// 0..kMaxDdsDomainId, --discovery-server against "host:port", --keystore must be a directory.
void AddDdsOptions(CLI::App& app, DdsOptions& options, const DdsOptionDefaults& defaults = {});

// Number checks for command-line options that, unlike CLI::NonNegativeNumber and
// CLI::PositiveNumber, also refuse nan and inf ("expected a finite number >= 0, got nan").
CLI::Validator FiniteNonNegativeNumber();
CLI::Validator FinitePositiveNumber();

// Parses a program's command line. Empty when the program should go on; otherwise the exit
// status it should return at once, after CLI11 printed the help (0) or the error with its
// usage line (domain::kBadInput, 2: CLI11's own codes, 105-109, are not the convoy's).
std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv);

}  // namespace convoy::dds
