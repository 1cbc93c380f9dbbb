#include "convoy/dds/participant.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <system_error>

#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>
#include <fastdds/dds/topic/qos/TopicQos.hpp>

#include "convoy/dds/return_code.hpp"
#include "convoy/dds/robot_id_filter.hpp"

namespace convoy::dds {

namespace fdds = eprosima::fastdds::dds;

namespace {

std::runtime_error ParticipantError(uint32_t domain_id, const std::string& profile,
                                    const std::string& what) {
  return std::runtime_error("creating DDS participant on domain " + std::to_string(domain_id) +
                            " with profile '" + (profile.empty() ? "<default>" : profile) +
                            "': " + what);
}

// Socket buffers of a secured participant (see the constructor).
constexpr std::uint32_t kSecureSocketBufferBytes = 4u << 20;

}  // namespace

// Remembers the partitions of every remote writer this participant discovers, for
// WriterInPartition (readers of per-robot streams check a sample's writer with it), and the
// remote participants with their authentication outcome, for DiscoveryReport.
class Participant::DiscoveryListener : public fdds::DomainParticipantListener {
 public:
  void on_participant_discovery(
      fdds::DomainParticipant* /*participant*/,
      eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS;
    const eprosima::fastrtps::rtps::GuidPrefix_t prefix = info.info.m_guid.guidPrefix;
    std::lock_guard lock(mutex_);
    if (info.status == Status::DISCOVERED_PARTICIPANT) {
      if (Peer* peer = Touch(prefix)) peer->state.name = info.info.m_participantName.to_string();
    } else if (info.status == Status::REMOVED_PARTICIPANT ||
               info.status == Status::DROPPED_PARTICIPANT) {
      peers_.erase(prefix);
    }
  }

  void onParticipantAuthentication(
      fdds::DomainParticipant* /*participant*/,
      eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ParticipantAuthenticationInfo::AUTHENTICATION_STATUS;
    std::lock_guard lock(mutex_);
    Peer* peer = Touch(info.guid.guidPrefix);
    if (info.status == Status::AUTHORIZED_PARTICIPANT) {
      if (peer != nullptr) peer->state.authenticated = true;
    } else {
      if (peer != nullptr) peer->state.refused = true;
      ++unauthorized_count_;
    }
  }

  std::vector<PeerState> Peers() const {
    std::lock_guard lock(mutex_);
    std::vector<PeerState> peers;
    const std::int64_t now_ns = SteadyNs();
    for (const auto& [prefix, peer] : peers_) {
      PeerState state = peer.state;
      state.known_for_s = static_cast<double>(now_ns - peer.first_seen_ns) * 1e-9;
      peers.push_back(std::move(state));
    }
    return peers;
  }

  void on_publisher_discovery(fdds::DomainParticipant* /*participant*/,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERY_STATUS;
    fdds::InstanceHandle_t handle;
    handle = info.info.guid();
    std::lock_guard lock(mutex_);
    if (info.status == Status::REMOVED_WRITER) {
      writers_.erase(handle);
    } else {
      writers_[handle] =
          RemoteWriter{info.info.topicName().to_string(), info.info.m_qos.m_partition.names()};
      // An endpoint announces where its participant takes user data (the participant's
      // user-data locators, unless it has its own): a UDP one among them means by UDP too.
      const auto& unicast = info.info.remote_locators().unicast;
      const bool udp = std::any_of(unicast.begin(), unicast.end(), [](const auto& locator) {
        return locator.kind == LOCATOR_KIND_UDPv4 || locator.kind == LOCATOR_KIND_UDPv6;
      });
      if (Peer* peer = Touch(info.info.guid().guidPrefix)) peer->state.user_data_over_udp |= udp;
    }
  }

  bool WriterInPartition(const fdds::InstanceHandle_t& writer, const std::string& partition) const {
    std::lock_guard lock(mutex_);
    const auto it = writers_.find(writer);
    if (it == writers_.end()) return false;
    for (const std::string& name : it->second.partitions) {
      if (name == partition) return true;
    }
    return false;
  }

  std::string Report(const std::string& topic_name) const {
    std::lock_guard lock(mutex_);
    std::string names;
    for (const auto& [prefix, peer] : peers_) {
      const std::string& name = peer.state.name;
      names += (names.empty() ? "" : ", ") + (name.empty() ? std::string("<unnamed>") : name);
      if (peer.state.authenticated) names += " (authenticated)";
      if (peer.state.refused) names += " (refused)";
    }
    int writers = 0;
    for (const auto& [handle, writer] : writers_) writers += writer.topic == topic_name ? 1 : 0;
    return "remote participants discovered: " + (names.empty() ? std::string("none") : names) +
           "; authentication failures: " + std::to_string(unauthorized_count_) +
           "; remote writers of '" + topic_name + "' discovered: " + std::to_string(writers);
  }

 private:
  struct RemoteWriter {
    std::string topic;
    std::vector<std::string> partitions;
  };
  struct Peer {
    PeerState state;
    std::int64_t first_seen_ns = 0;
  };
  static std::int64_t SteadyNs() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }
  // The peer of `prefix`, made (first seen now) if new; nullptr once kMaxTrackedPeers are
  // tracked (refused peers are never removed by discovery: a spray of made-up participants
  // must not grow this without bound). Under mutex_.
  Peer* Touch(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix) {
    const auto it = peers_.find(prefix);
    if (it != peers_.end()) return &it->second;
    if (peers_.size() >= kMaxTrackedPeers) return nullptr;
    Peer& peer = peers_[prefix];
    peer.first_seen_ns = SteadyNs();
    return &peer;
  }
  static constexpr std::size_t kMaxTrackedPeers = 1024;

  mutable std::mutex mutex_;
  std::map<fdds::InstanceHandle_t, RemoteWriter> writers_;
  std::map<eprosima::fastrtps::rtps::GuidPrefix_t, Peer> peers_;
  std::uint64_t unauthorized_count_ = 0;
};

std::vector<std::pair<std::string, std::string>> SecurityProperties(const std::string& keystore,
                                                                    const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path store = fs::absolute(keystore);
  const fs::path identity = store / "participants" / name;
  const std::string context = "DDS Security keystore '" + store.string() + "'";
  if (!fs::is_directory(store)) {
    throw std::runtime_error(context + ": no such directory (make one with `convoy security init " +
                             keystore + " --robots N`)");
  }
  if (name.empty()) throw std::runtime_error(context + ": the participant has no name");
  const auto uri_of = [&](const fs::path& file) {
    std::ifstream probe(file);
    if (!probe) {
      const std::string cause = fs::exists(file) ? "not readable" : "missing";
      std::string fix;
      if (name.rfind("convoy-agent-", 0) == 0) {
        fix = " (`convoy security add-robot " + keystore + " " + name.substr(13) +
              "` adds a robot's identities)";
      }
      throw std::runtime_error(context + ": " + file.string() + " is " + cause +
                               ", needed by participant '" + name + "'" + fix);
    }
    return "file://" + file.string();
  };
  const std::string pki = "dds.sec.auth.builtin.PKI-DH.";
  const std::string access = "dds.sec.access.builtin.Access-Permissions.";
  return {
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {pki + "identity_ca", uri_of(store / "identity_ca.pem")},
      {pki + "identity_certificate", uri_of(identity / "cert.pem")},
      {pki + "private_key", uri_of(identity / "key.pem")},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {access + "permissions_ca", uri_of(store / "permissions_ca.pem")},
      {access + "governance", uri_of(store / "governance.p7s")},
      {access + "permissions", uri_of(identity / "permissions.p7s")},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
}

namespace {

// Whether this process can read `path`: never throws (a build tree under a directory it may not
// enter, e.g. an installed binary run as the convoy user, is simply not there for it).
bool Readable(const std::string& path) { return ::access(path.c_str(), R_OK) == 0; }

}  // namespace

std::string ResolveProfilesFile(std::string_view explicit_path) {
  std::string chosen;
  std::string origin;
  if (!explicit_path.empty()) {
    chosen = std::string(explicit_path);
    origin = "given path";
  } else if (const char* from_env = std::getenv("CONVOY_DDS_PROFILES_FILE");
             from_env != nullptr && *from_env != '\0') {
    chosen = from_env;
    origin = "CONVOY_DDS_PROFILES_FILE";
  } else if (Readable(CONVOY_DDS_SOURCE_PROFILES_FILE)) {
    chosen = CONVOY_DDS_SOURCE_PROFILES_FILE;
    origin = "source tree";
  } else {
    chosen = CONVOY_DDS_INSTALLED_PROFILES_FILE;
    origin = "install prefix";
    // A package installs under another prefix than the build's (/usr, not /usr/local): the
    // profiles are then at PREFIX/share/convoy/dds beside PREFIX/bin/<this executable>.
    std::error_code error;
    const std::filesystem::path beside =
        std::filesystem::read_symlink("/proc/self/exe", error).parent_path().parent_path() /
        "share/convoy/dds/convoy_profiles.xml";
    if (!Readable(chosen) && !error && Readable(beside.string())) {
      chosen = beside.string();
      origin = "the executable's prefix";
    }
  }
  if (!Readable(chosen)) {
    throw std::runtime_error("DDS profiles file '" + chosen + "' (" + origin +
                             "): " + std::strerror(errno));
  }
  return chosen;
}

void LoadProfilesFile(const std::string& path) {
  if (!Readable(path)) {
    throw std::runtime_error("loading DDS profiles file '" + path + "': " + std::strerror(errno));
  }
  const ReturnCode code =
      fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(path);
  CheckReturnCode(code, "loading DDS profiles file '" + path +
                            "' (Fast DDS rejected it; its log above says where)");
}

Participant::Participant(const ParticipantConfig& config)
    : domain_id_(config.domain_id),
      profile_(config.participant_profile),
      discovery_listener_(std::make_unique<DiscoveryListener>()) {
  if (!config.profiles_file.empty()) LoadProfilesFile(config.profiles_file);

  fdds::DomainParticipantFactory* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos = factory->get_default_participant_qos();
  if (!profile_.empty() &&
      factory->get_participant_qos_from_profile(profile_, qos) != ReturnCode::RETCODE_OK) {
    throw ParticipantError(
        domain_id_, profile_,
        "no such participant profile (loaded profiles file: '" +
            (config.profiles_file.empty() ? std::string("<none>") : config.profiles_file) + "')");
  }
  if (!config.name.empty()) qos.name(config.name);
  if (!config.discovery_server.empty()) {
    // Server i of the list gets the GUID prefix of `fast-discovery-server -i i`, as Fast DDS
    // does for $ROS_DISCOVERY_SERVER.
    auto& discovery = qos.wire_protocol().builtin.discovery_config;
    eprosima::fastdds::rtps::RemoteServerList_t servers;
    if (!eprosima::fastdds::rtps::load_environment_server_info(config.discovery_server, servers)) {
      throw ParticipantError(domain_id_, profile_,
                             "discovery server '" + config.discovery_server +
                                 "': expected host:port (an IPv4 address or a resolvable name)");
    }
    discovery.discoveryProtocol = eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT;
    discovery.m_DiscoveryServers = std::move(servers);
  }

  if (!config.keystore.empty()) {
    try {
      for (auto& [property, value] : SecurityProperties(config.keystore, config.name)) {
        qos.properties().properties().emplace_back(property, value);
      }
      // Secured, Fast DDS 2.9.1 carries this host's user data over UDP too, not only shared
      // memory: the recorder's socket, which takes every agent's torques, overflowed the
      // default 208 KiB buffer in bursts (100-140 ticks lost per run, counted in
      // /proc/net/udp). The kernel caps the size at net.core.rmem_max / wmem_max.
      if (qos.transport().listen_socket_buffer_size < kSecureSocketBufferBytes) {
        qos.transport().listen_socket_buffer_size = kSecureSocketBufferBytes;
      }
      if (qos.transport().send_socket_buffer_size < kSecureSocketBufferBytes) {
        qos.transport().send_socket_buffer_size = kSecureSocketBufferBytes;
      }
    } catch (const std::runtime_error& error) {
      throw ParticipantError(domain_id_, profile_, error.what());
    }
  }

  // The status mask leaves the listener only the discovery callbacks (they have no mask).
  participant_ = CreateWithOwnSharedMemoryPorts(*factory, qos, config.host_local_user_data);
  if (participant_ == nullptr) {
    // Fast DDS logs asynchronously: its own account of the refusal (which file, which check)
    // must be out before the caller reports ours and exits.
    fdds::Log::Flush();
    if (config.keystore.empty()) {
      throw ParticipantError(domain_id_, profile_,
                             "Fast DDS refused (domain id out of range, ports exhausted or an "
                             "inconsistent QoS; see its log)");
    }
    const std::string cause = DiagnoseSecureParticipant(config.keystore, config.name);
    throw ParticipantError(
        domain_id_, profile_,
        "Fast DDS refused the secure participant '" + config.name + "' of keystore '" +
            config.keystore + "': " +
            (cause.empty() ? std::string("its certificates and signatures check out; see its log "
                                         "above (permissions that do not name this identity or "
                                         "this domain, or are not valid now?)")
                           : cause));
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT, nullptr,
                                              fdds::StatusMask::none());
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT, nullptr,
                                                fdds::StatusMask::none());
  std::string setup_error;
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    setup_error = "creating the publisher/subscriber failed";
  } else {
    try {
      RegisterRobotIdFilter(*participant_);
    } catch (const std::runtime_error& error) {
      setup_error = error.what();
    }
  }
  if (!setup_error.empty()) {
    const ReturnCode cleanup_code = participant_->delete_contained_entities();
    const ReturnCode delete_code = factory->delete_participant(participant_);
    throw ParticipantError(
        domain_id_, profile_,
        setup_error + " (cleanup: " + ToString(cleanup_code) + ", " + ToString(delete_code) + ")");
  }
}

Participant::~Participant() {
  if (endpoint_count_.load() != 0) {
    std::fprintf(stderr,
                 "convoy::dds::Participant destroyed while %d Writer/Reader(s) still use it: "
                 "destroy them first\n",
                 endpoint_count_.load());
    std::abort();
  }
  const ReturnCode contained_code = participant_->delete_contained_entities();
  const ReturnCode delete_code =
      fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  if (contained_code != ReturnCode::RETCODE_OK || delete_code != ReturnCode::RETCODE_OK) {
    std::fprintf(stderr,
                 "convoy::dds::Participant (domain %u): deleting entities: %s, deleting the "
                 "participant: %s\n",
                 domain_id_, ToString(contained_code), ToString(delete_code));
  }
}

namespace {

// The entity of `cache` for `partitions`, made by `create(qos)` with `qos` in those partitions
// the first time. `kind` names it in the error.
template <typename Entity, typename Qos, typename Create>
Entity& PartitionedEntity(std::map<std::vector<std::string>, Entity*>& cache,
                          const std::vector<std::string>& partitions, Qos qos, Create create,
                          const char* kind) {
  Entity*& entity = cache[partitions];
  if (entity == nullptr) {
    for (const std::string& partition : partitions) qos.partition().push_back(partition.c_str());
    entity = create(qos);
    if (entity == nullptr) {
      cache.erase(partitions);
      throw std::runtime_error(std::string("creating a ") + kind + " in partition '" +
                               partitions.front() + "' (of " + std::to_string(partitions.size()) +
                               "): Fast DDS refused (with DDS Security: the permissions do not "
                               "grant that partition)");
    }
  }
  return *entity;
}

}  // namespace

fdds::Publisher& Participant::PublisherFor(const std::vector<std::string>& partitions) {
  if (partitions.empty()) return *publisher_;
  std::lock_guard lock(partitioned_mutex_);
  return PartitionedEntity(
      partitioned_publishers_, partitions, participant_->get_default_publisher_qos(),
      [this](const fdds::PublisherQos& qos) {
        return participant_->create_publisher(qos, nullptr, fdds::StatusMask::none());
      },
      "publisher");
}

fdds::Subscriber& Participant::SubscriberFor(const std::vector<std::string>& partitions) {
  if (partitions.empty()) return *subscriber_;
  std::lock_guard lock(partitioned_mutex_);
  return PartitionedEntity(
      partitioned_subscribers_, partitions, participant_->get_default_subscriber_qos(),
      [this](const fdds::SubscriberQos& qos) {
        return participant_->create_subscriber(qos, nullptr, fdds::StatusMask::none());
      },
      "subscriber");
}

bool Participant::WriterInPartition(const fdds::InstanceHandle_t& writer,
                                    const std::string& partition) const {
  return discovery_listener_->WriterInPartition(writer, partition);
}

std::string Participant::DiscoveryReport(const std::string& topic_name) const {
  return discovery_listener_->Report(topic_name);
}

// A shared-memory locator names its host as Fast DDS's own do (SHMLocator, not a public
// header): 'U' for unicast, then the 16-bit host id, low byte first, which is also bytes 2 and 3
// of every GUID prefix made on this host. So such a participant is created disabled, its
// locators built from its own GUID prefix, and then enabled.
//
// Its shared-memory ports are this process's (kOwnSharedMemoryPortBase + pid, unique among live
// processes, + k * 2^22 for the process's k-th further port), not the well-known ones of its
// participant id. In Fast DDS 2.9.1 every process's first participant tries the same
// well-known ports and takes the first it can open, so a process restarted after a SIGKILL gets
// the killed one's. It finds the killed one's port a zombie, removes it and makes a new one;
// writers that still had the old one open regenerate theirs when they notice the dead listener, and
// one of them may find the new port a zombie too, remove it and make another that nobody reads
// (eProsima/Fast-DDS#5053, PR #4728, not in 2.9.1). Measured: a restarted convoy-driver's discovery
// port 7422 was reset by the driver at restart and again by agent 1 a second later; from then on no
// discovery message reached the driver over shared memory: it matched no endpoint in 17 s, nor did
// three fresh participants of its agent (the HIL restart test failed so in 6 of 73 runs). A port of
// its own is opened by nobody before it.
namespace {

std::uint32_t ProcessUniqueSharedMemoryPort() {
  static std::atomic<std::uint32_t> made = 0;
  // pid_max is at most 2^22: the ports of live processes never collide.
  return kOwnSharedMemoryPortBase + static_cast<std::uint32_t>(getpid()) + (made++ << 22);
}

// Whether the participant has a transport of descriptor type Descriptor (the built-in
// transports are UDPv4 and shared memory).
template <class Descriptor>
bool HasTransport(const fdds::DomainParticipantQos& qos) {
  if (qos.transport().use_builtin_transports) return true;
  const auto& user_transports = qos.transport().user_transports;
  return std::any_of(user_transports.begin(), user_transports.end(), [](const auto& descriptor) {
    return dynamic_cast<const Descriptor*>(descriptor.get()) != nullptr;
  });
}

}  // namespace

fdds::DomainParticipant* Participant::CreateWithOwnSharedMemoryPorts(
    fdds::DomainParticipantFactory& factory, const fdds::DomainParticipantQos& qos,
    bool host_local_user_data) {
  const bool shared_memory =
      HasTransport<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(qos);
  if (host_local_user_data && !shared_memory) {
    throw ParticipantError(domain_id_, profile_,
                           "host-local user data (--host-local) needs the shared-memory "
                           "transport, and the profile has none (no built-in transports, no SHM "
                           "transport among its own)");
  }
  // Ports of its own where the profile leaves the locators to Fast DDS and has UDPv4 beside
  // shared memory (the default): for discovery, and for user data. The UDPv4 locators are Fast
  // DDS's defaults (any interface, port 0: the participant id's well-known ports, filled in at
  // enable; discovery by UDPv4 multicast, which makes Fast DDS leave out shared-memory multicast).
  const auto& wire = qos.wire_protocol();
  const bool fast_dds_defaults =
      shared_memory && HasTransport<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(qos);
  const bool own_discovery_port = fast_dds_defaults &&
                                  wire.builtin.metatrafficUnicastLocatorList.empty() &&
                                  wire.builtin.metatrafficMulticastLocatorList.empty();
  const bool own_user_data_port =
      host_local_user_data || (fast_dds_defaults && wire.default_unicast_locator_list.empty() &&
                               wire.default_multicast_locator_list.empty());
  // The factory's autoenable is the process's: one creation at a time, so that no other one
  // happens while it is off.
  static std::mutex creating;
  std::lock_guard lock(creating);
  if (!own_discovery_port && !own_user_data_port) {
    return factory.create_participant(domain_id_, qos, discovery_listener_.get(),
                                      fdds::StatusMask::none());
  }
  fdds::DomainParticipantFactoryQos factory_qos;
  factory.get_qos(factory_qos);
  const bool autoenable = factory_qos.entity_factory().autoenable_created_entities;
  factory_qos.entity_factory().autoenable_created_entities = false;
  factory.set_qos(factory_qos);
  fdds::DomainParticipant* participant = factory.create_participant(
      domain_id_, qos, discovery_listener_.get(), fdds::StatusMask::none());
  factory_qos.entity_factory().autoenable_created_entities = autoenable;
  factory.set_qos(factory_qos);
  if (participant == nullptr) return nullptr;
  const eprosima::fastrtps::rtps::GuidPrefix_t& prefix = participant->guid().guidPrefix;
  const auto shared_memory_locator = [&prefix] {
    eprosima::fastrtps::rtps::Locator_t locator(LOCATOR_KIND_SHM, ProcessUniqueSharedMemoryPort());
    locator.address[0] = 'U';
    locator.address[1] = prefix.value[2];
    locator.address[2] = prefix.value[3];
    return locator;
  };
  const auto udp_any = [] {
    eprosima::fastrtps::rtps::Locator_t locator(LOCATOR_KIND_UDPv4, 0);
    locator.set_Invalid_Address();  // any interface, as Fast DDS's default
    return locator;
  };
  fdds::DomainParticipantQos own_ports = qos;
  auto& own_wire = own_ports.wire_protocol();
  if (own_discovery_port) {
    eprosima::fastrtps::rtps::Locator_t udp_multicast(LOCATOR_KIND_UDPv4, 0);
    eprosima::fastrtps::rtps::IPLocator::setIPv4(udp_multicast, 239, 255, 0, 1);
    own_wire.builtin.metatrafficUnicastLocatorList.push_back(shared_memory_locator());
    own_wire.builtin.metatrafficUnicastLocatorList.push_back(udp_any());
    own_wire.builtin.metatrafficMulticastLocatorList.push_back(udp_multicast);
  }
  if (own_user_data_port) {
    own_wire.default_unicast_locator_list.clear();
    own_wire.default_unicast_locator_list.push_back(shared_memory_locator());
    if (!host_local_user_data) own_wire.default_unicast_locator_list.push_back(udp_any());
    own_wire.default_multicast_locator_list.clear();
  }
  // Enabling is where Fast DDS checks the rest too (DDS Security's credentials, the ports): a
  // refusal is reported as one of create_participant's, by the caller, with its diagnosis.
  if (participant->set_qos(own_ports) != ReturnCode::RETCODE_OK ||
      participant->enable() != ReturnCode::RETCODE_OK) {
    factory.delete_participant(participant);
    return nullptr;
  }
  return participant;
}

std::vector<PeerState> Participant::Peers() const { return discovery_listener_->Peers(); }

bool HandshakeStuck(const std::vector<PeerState>& peers, const std::string& name, double after_s) {
  bool stuck = false;
  for (const PeerState& peer : peers) {
    if (peer.name != name) continue;
    if (peer.authenticated) return false;  // one of that name got through
    if (!peer.refused && peer.known_for_s >= after_s) stuck = true;
  }
  return stuck;
}

bool DiscoveredFor(const std::vector<PeerState>& peers, const std::string& name, double after_s,
                   bool authenticated_only) {
  for (const PeerState& peer : peers) {
    if (peer.name == name && !peer.refused && peer.known_for_s >= after_s &&
        (peer.authenticated || !authenticated_only)) {
      return true;
    }
  }
  return false;
}

fdds::Topic& Participant::TopicFor(const std::string& topic_name, fdds::TypeSupport type) {
  std::lock_guard lock(topics_mutex_);
  const std::string type_name = type.get_type_name();
  const std::string context = "creating topic '" + topic_name + "' of type '" + type_name + "'";
  if (const auto it = topics_.find(topic_name); it != topics_.end()) {
    if (it->second->get_type_name() != type_name) {
      throw std::runtime_error(context + ": the participant already has it with type '" +
                               it->second->get_type_name() + "'");
    }
    return *it->second;
  }
  if (participant_->find_type(type_name).empty()) {
    CheckReturnCode(type.register_type(participant_), context + ": registering the type");
  }
  fdds::Topic* topic = participant_->create_topic(topic_name, type_name, fdds::TOPIC_QOS_DEFAULT,
                                                  nullptr, fdds::StatusMask::none());
  if (topic == nullptr) throw std::runtime_error(context + ": Fast DDS refused (see its log)");
  topics_.emplace(topic_name, topic);
  return *topic;
}

}  // namespace convoy::dds
