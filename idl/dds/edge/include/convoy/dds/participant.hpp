#pragma once
// RAII owner of one Fast DDS DomainParticipant with its Publishers and Subscribers (the
// default-partition pair, and one per partition list the per-robot streams ask for), and of the
// topics its writers and readers share; optionally secured (ParticipantConfig::keystore).
// Setup throws std::runtime_error with context; nothing here is meant for the control loop.
#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fastdds/dds/common/InstanceHandle.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>

#include <fastdds/dds/topic/TypeSupport.hpp>
#include "convoy/dds/shm_ports.hpp"
#include "convoy/dds/topics.hpp"

namespace convoy::dds {

// Where the convoy QoS profiles are: `explicit_path` if not empty, else the environment
// variable CONVOY_DDS_PROFILES_FILE if set, else deploy/dds/convoy_profiles.xml of the source
// tree this was built from if it exists, else the installed share/convoy/dds copy.
// Throws std::runtime_error if the chosen file does not exist.
std::string ResolveProfilesFile(std::string_view explicit_path = {});

// Loads an XML profiles file into the process-wide DomainParticipantFactory. Loading the same
// file again is harmless. Throws std::runtime_error if the file is missing or rejected.
void LoadProfilesFile(const std::string& path);

struct ParticipantConfig {
  uint32_t domain_id = 0;  // 0..domain::kMaxDdsDomainId (UDP port arithmetic of RTPS)
  // XML profiles file loaded before the participant is created; empty: none (Fast DDS still
  // loads DEFAULT_FASTRTPS_PROFILES.xml / $FASTRTPS_DEFAULT_PROFILES_FILE on its own).
  std::string profiles_file;
  // Participant profile name (e.g. kDefaultParticipantProfile); empty: the factory default.
  std::string participant_profile;
  // Participant name seen by discovery and tools; empty: the profile's name.
  std::string name;
  // "host:port" (several: separated by ';', as in $ROS_DISCOVERY_SERVER): the participant is a
  // CLIENT of the discovery server(s) there, whatever discovery the profile sets (the
  // environment variable only converts SIMPLE profiles, and the client profiles name a fixed
  // 127.0.0.1:11811). Empty: the profile's discovery.
  std::string discovery_server;
  // A keystore made by `convoy security init` (security/convoy_security.py): non-empty turns on
  // DDS Security (PKI-DH authentication, signed governance and permissions, AES-GCM-GMAC) with
  // the identity `name` of that keystore (KEYSTORE/participants/<name>/). Empty: plain DDS.
  std::string keystore;
  // User data (every topic's samples) by shared memory only: the participant announces a
  // shared-memory locator for it and no UDP one, so it reaches, and is reached by, participants
  // on this host only (discovery still goes over the profile's transports, e.g. UDP to a
  // discovery server). For a launch on one host. Why: with both built-in transports Fast DDS
  // 2.9.1 sends every sample to a reader on the same host twice, by shared memory and by UDP to
  // 127.0.0.1 (a lockstep convoy of 4: 20 UDP datagrams a tick; every receiver also woken by its
  // UDP thread for the copy it then drops). The profile must have the shared-memory transport
  // (the built-in transports, not a UDP-only profile).
  bool host_local_user_data = false;
};

// The DDS Security properties of participant `name` with `keystore` (see
// ParticipantConfig::keystore), as name/value pairs. Throws std::runtime_error naming the first
// file of the keystore that is missing or unreadable, and what to run to make it.
std::vector<std::pair<std::string, std::string>> SecurityProperties(const std::string& keystore,
                                                                    const std::string& name);

// Why participant `name` of `keystore` cannot join secured, as the builtin plugins check it
// (the identity certificate issued by the identity CA, valid now, matching its key; governance
// and permissions signed by the permissions CA): the first problem, naming its file; empty if
// these checks pass. Fast DDS logs some of them only as "initialization error".
std::string DiagnoseSecureParticipant(const std::string& keystore, const std::string& name);

// The participant of a process called `name` from its own config's DDS fields (domain_id,
// profiles_file, participant_profile, discovery_server, keystore, host_local_user_data): the
// profiles file resolved by ResolveProfilesFile (which throws std::runtime_error for a named file
// that does not exist), an empty profile standing for kDefaultParticipantProfile.
template <typename Config>
ParticipantConfig ParticipantConfigFor(const Config& config, std::string name) {
  ParticipantConfig participant;
  participant.domain_id = static_cast<uint32_t>(config.domain_id);
  participant.profiles_file = ResolveProfilesFile(config.profiles_file);
  participant.participant_profile = config.participant_profile.empty()
                                        ? std::string(kDefaultParticipantProfile)
                                        : std::string(config.participant_profile);
  participant.name = std::move(name);
  participant.discovery_server = config.discovery_server;
  participant.keystore = config.keystore;
  participant.host_local_user_data = config.host_local_user_data;
  return participant;
}

// A remote participant as this one's discovery and authentication saw it.
struct PeerState {
  std::string name;            // its participant name (as it announces it: not authenticated)
  bool authenticated = false;  // secured: its handshake succeeded
  bool refused = false;        // secured: its handshake failed (another CA, plain DDS, ...)
  double known_for_s = 0.0;    // since it was first discovered or heard from
  // One of its writers announced a UDP locator for user data (a participant with
  // host_local_user_data announces none).
  bool user_data_over_udp = false;
};

// Secured: whether the handshake with the participant called `name` is stuck, i.e. one was
// discovered `after_s` or longer ago and neither authenticated nor refused, and none of that
// name authenticated. (Fast DDS 2.9.1 sometimes leaves a handshake with a peer that started at
// the same moment in that state for good; a fresh participant gets through.)
bool HandshakeStuck(const std::vector<PeerState>& peers, const std::string& name, double after_s);
// Whether a participant called `name` has been known `after_s` or longer and was not refused
// (authenticated_only, for a secured participant: and authenticated).
bool DiscoveredFor(const std::vector<PeerState>& peers, const std::string& name, double after_s,
                   bool authenticated_only);

class Participant {
 public:
  explicit Participant(const ParticipantConfig& config);
  // Deletes all DDS entities. Every Writer/Reader made from this participant must already be
  // destroyed (checked: aborts otherwise, as that would leave them dangling).
  ~Participant();

  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  Participant(Participant&&) = delete;
  Participant& operator=(Participant&&) = delete;

  uint32_t domain_id() const { return domain_id_; }
  const std::string& profile() const { return profile_; }

  // The topic `topic_name` of the type `type`: registers the type and creates the topic the
  // first time, returns the same topic afterwards. Throws if the name is already used by a
  // topic of another type.
  eprosima::fastdds::dds::Topic& TopicFor(const std::string& topic_name,
                                          eprosima::fastdds::dds::TypeSupport type);

  eprosima::fastdds::dds::DomainParticipant& native() { return *participant_; }
  // The default-partition publisher and subscriber.
  eprosima::fastdds::dds::Publisher& publisher() { return *publisher_; }
  eprosima::fastdds::dds::Subscriber& subscriber() { return *subscriber_; }
  // A publisher (subscriber) in exactly these partitions, made the first time and shared by
  // every writer (reader) that asks for the same list; an empty list is the default one.
  // Throws std::runtime_error if Fast DDS refuses it.
  eprosima::fastdds::dds::Publisher& PublisherFor(const std::vector<std::string>& partitions);
  eprosima::fastdds::dds::Subscriber& SubscriberFor(const std::vector<std::string>& partitions);

  // Whether the remote writer `writer` (SampleInfo::publication_handle) was discovered in
  // `partition` (the exact name: a writer whose partition is a pattern such as "robot_*" is not
  // in "robot_5"). False for a writer this participant has not discovered (yet).
  bool WriterInPartition(const eprosima::fastdds::dds::InstanceHandle_t& writer,
                         const std::string& partition) const;

  // What discovery found, for a log line when an expected stream stays silent: the remote
  // participants by name (secured: which ones authenticated), the authentication failures,
  // and how many remote writers of `topic_name` were discovered.
  std::string DiscoveryReport(const std::string& topic_name) const;
  // Every remote participant discovered and not yet gone.
  std::vector<PeerState> Peers() const;

  // Bookkeeping of the Writers/Readers that live on this participant (see ~Participant).
  void AttachEndpoint() { ++endpoint_count_; }
  void DetachEndpoint() { --endpoint_count_; }

 private:
  class DiscoveryListener;
  // The participant, with shared-memory ports of this process's own (kOwnSharedMemoryPortBase) for
  // discovery and user data where the profile leaves the locators to Fast DDS and has UDPv4
  // and shared memory, and for user data alone with `host_local_user_data` (ParticipantConfig):
  // created disabled, given those locators, then enabled. nullptr if Fast DDS refuses it (its
  // QoS, its locators, its DDS Security credentials); throws std::runtime_error
  // (ParticipantError) if it is host-local and has no shared-memory transport.
  eprosima::fastdds::dds::DomainParticipant* CreateWithOwnSharedMemoryPorts(
      eprosima::fastdds::dds::DomainParticipantFactory& factory,
      const eprosima::fastdds::dds::DomainParticipantQos& qos, bool host_local_user_data);

  uint32_t domain_id_;
  std::string profile_;
  // Declared before participant_: it outlives the DomainParticipant that calls it.
  std::unique_ptr<DiscoveryListener> discovery_listener_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::mutex topics_mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
  std::mutex partitioned_mutex_;
  std::map<std::vector<std::string>, eprosima::fastdds::dds::Publisher*> partitioned_publishers_;
  std::map<std::vector<std::string>, eprosima::fastdds::dds::Subscriber*> partitioned_subscribers_;
  std::atomic<int> endpoint_count_ = 0;
};

}  // namespace convoy::dds
