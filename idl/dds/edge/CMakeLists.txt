# convoy::dds: the thin typed DDS edge over convoy::idl. Participant (RAII, XML profiles),
# Writer<T> / Reader<T> (named QoS profiles, every ReturnCode checked, a latest-sample-per-robot
# mailbox and callbacks so the control loop never blocks on DDS), WaitForMatched, and the DDS
# options of every process's command line (DdsOptions), and the service manager's notify
# protocol (ServiceNotifier: READY=1, WATCHDOG=1 on $NOTIFY_SOCKET, no libsystemd), used by
# `convoy discovery` (a discovery server that notifies), and real-time scheduling for the
# processes of a real-time run (EnterRealtimeScheduling: SCHED_FIFO, mlockall, with a fallback).
set(convoy_dds_profiles_source ${PROJECT_SOURCE_DIR}/deploy/dds/convoy_profiles.xml)
set(convoy_dds_profiles_installed_dir share/convoy/dds)

add_library(convoy_dds
  src/dds_options.cpp
  src/discovery_service.cpp
  src/domain_claim.cpp
  src/endpoint.cpp
  src/participant.cpp
  src/realtime_scheduling.cpp
  src/return_code.cpp
  src/robot_id_filter.cpp
  src/security_diagnosis.cpp
  src/service_notify.cpp
  src/stop_signals.cpp
)
add_library(convoy::dds ALIAS convoy_dds)
target_include_directories(convoy_dds PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
find_package(OpenSSL REQUIRED)
target_link_libraries(convoy_dds PUBLIC convoy::idl convoy::domain fastrtps fastcdr
  PRIVATE CLI11::CLI11 OpenSSL::Crypto)
target_compile_features(convoy_dds PUBLIC cxx_std_20)
target_compile_definitions(convoy_dds PRIVATE
  CONVOY_DDS_SOURCE_PROFILES_FILE="${convoy_dds_profiles_source}"
  CONVOY_DDS_INSTALLED_PROFILES_FILE="${CMAKE_INSTALL_PREFIX}/${convoy_dds_profiles_installed_dir}/convoy_profiles.xml")
set_target_properties(convoy_dds PROPERTIES POSITION_INDEPENDENT_CODE ON)
convoy_strict_warnings(convoy_dds)

install(TARGETS convoy_dds EXPORT convoyTargets ARCHIVE DESTINATION lib)
install(DIRECTORY include/ DESTINATION include)
install(FILES ${convoy_dds_profiles_source} DESTINATION ${convoy_dds_profiles_installed_dir})
