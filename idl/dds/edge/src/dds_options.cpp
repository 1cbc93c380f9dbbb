#include "convoy/dds/dds_options.hpp"

#include <CLI/CLI.hpp>
#include <cmath>
#include <exception>
#include <string>

#include "convoy/dds/topics.hpp"
#include "convoy/domain/dds_address.hpp"
#include "convoy/domain/exit_code.hpp"

namespace convoy::dds {

std::uint32_t DdsOptions::DomainOr(int fallback) const {
  return domain_id.value_or(static_cast<std::uint32_t>(fallback));
}

std::string DdsOptions::ProfileOr(const std::string& fallback) const {
  if (!participant_profile.empty()) return participant_profile;
  return fallback.empty() ? std::string(kDefaultParticipantProfile) : fallback;
}

std::vector<std::string> DdsOptions::ToArgs() const {
  std::vector<std::string> args;
  AppendArgs(args);
  return args;
}

void DdsOptions::AppendArgs(std::vector<std::string>& args) const {
  if (domain_id) args.insert(args.end(), {"--domain", std::to_string(*domain_id)});
  if (!profiles_file.empty()) args.insert(args.end(), {"--profiles-file", profiles_file});
  if (!participant_profile.empty()) {
    args.insert(args.end(), {"--participant-profile", participant_profile});
  }
  if (!discovery_server.empty()) {
    args.insert(args.end(), {"--discovery-server", discovery_server});
  }
  if (!keystore.empty()) args.insert(args.end(), {"--keystore", keystore});
  if (host_local) args.push_back("--host-local");
}

namespace {

CLI::Validator FiniteNumber(const char* what, bool (*accept)(double)) {
  return CLI::Validator(
      [what, accept](std::string& text) {
        double value = 0.0;
        std::size_t used = 0;
        try {
          value = std::stod(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used != text.size() || used == 0 || !std::isfinite(value) || !accept(value)) {
          return "expected a finite number " + std::string(what) + ", got \"" + text + "\"";
        }
        return std::string();
      },
      std::string("NUMBER ") + what);
}

}  // namespace

CLI::Validator FiniteNonNegativeNumber() {
  return FiniteNumber(">= 0", [](double v) { return v >= 0.0; });
}

CLI::Validator FinitePositiveNumber() {
  return FiniteNumber("> 0", [](double v) { return v > 0.0; });
}

std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? domain::kOk : domain::kBadInput;
  }
  return std::nullopt;
}

void AddDdsOptions(CLI::App& app, DdsOptions& options, const DdsOptionDefaults& defaults) {
  app.add_option("--domain", options.domain_id,
                 "DDS domain id (0.." + std::to_string(domain::kMaxDdsDomainId) +
                     "); default: " + defaults.domain)
      ->check(CLI::Range(0, domain::kMaxDdsDomainId));
  app.add_option("--profiles-file", options.profiles_file,
                 "Fast DDS XML profiles; default: $CONVOY_DDS_PROFILES_FILE, else "
                 "deploy/dds/convoy_profiles.xml of the source tree, else the installed copy")
      ->check(CLI::ExistingFile);
  app.add_option("--participant-profile", options.participant_profile,
                 "participant profile of the profiles file (convoy_default, convoy_udp_only, "
                 "convoy_discovery_client, ...); default: " +
                     defaults.participant_profile);
  const CLI::Validator host_port(
      [](std::string& text) {
        return domain::ParseHostPort(text)
                   ? std::string()
                   : "expected \"host:port\" with a port in 1..65535, got \"" + text + "\"";
      },
      "HOST:PORT");
  app.add_option("--discovery-server", options.discovery_server,
                 "be a client of the Fast DDS discovery server at HOST:PORT (server id 0, as "
                 "`fast-discovery-server -i 0` starts it), whatever discovery the participant "
                 "profile sets; default: the profile's discovery")
      ->check(host_port);
  app.add_option("--keystore", options.keystore,
                 "join secured (DDS Security: authenticated, access-controlled, encrypted) with "
                 "this process's identity of the keystore DIR (`convoy security init DIR`); "
                 "default: plain DDS")
      ->check(CLI::ExistingDirectory);
  app.add_flag("--host-local", options.host_local,
               "user data by shared memory only, none by UDP: this process then reaches (and is "
               "reached by) participants on this host only; discovery is unchanged. `convoy "
               "launch` sets it for a plain launch on one host (Fast DDS 2.9.1 otherwise sends "
               "every sample to a reader on this host twice, by shared memory and by UDP). Needs "
               "a profile with the shared-memory transport");
}

}  // namespace convoy::dds
