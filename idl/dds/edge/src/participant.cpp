#include "convoy/dds/participant.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>
#include <fastdds/dds/topic/qos/TopicQos.hpp>
#include <fastdds/rtps/attributes/ServerAttributes.h>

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
  } else if (std::filesystem::exists(CONVOY_DDS_SOURCE_PROFILES_FILE)) {
    chosen = CONVOY_DDS_SOURCE_PROFILES_FILE;
    origin = "source tree";
  } else {
    chosen = CONVOY_DDS_INSTALLED_PROFILES_FILE;
    origin = "install prefix";
  }
  if (!std::filesystem::exists(chosen)) {
    throw std::runtime_error("DDS profiles file '" + chosen + "' (" + origin + ") does not exist");
  }
  return chosen;
}

void LoadProfilesFile(const std::string& path) {
  if (!std::filesystem::exists(path)) {
    throw std::runtime_error("loading DDS profiles file '" + path + "': no such file");
  }
  const ReturnCode code =
      fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(path);
  CheckReturnCode(code, "loading DDS profiles file '" + path +
                            "' (Fast DDS rejected it; its log above says where)");
}

Participant::Participant(const ParticipantConfig& config)
    : domain_id_(config.domain_id), profile_(config.participant_profile) {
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

  participant_ = factory->create_participant(domain_id_, qos, nullptr, fdds::StatusMask::none());
  if (participant_ == nullptr) {
    throw ParticipantError(domain_id_, profile_,
                           "Fast DDS refused (domain id out of range, ports exhausted or an "
                           "inconsistent QoS; see its log)");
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
