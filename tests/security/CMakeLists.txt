# DDS Security (label integration, and security): the keystore tool's own tests, and secured
# launches attacked by convoy-intruder (a participant that forges torques, assignments,
# commands and poses). Every launch has its own DDS domain (the launcher's lock) and a hard
# timeout.
find_package(Python3 REQUIRED COMPONENTS Interpreter)

add_executable(convoy-intruder intruder.cpp)
target_link_libraries(convoy-intruder PRIVATE convoy::dds CLI11::CLI11)
convoy_strict_warnings(convoy-intruder)

add_test(NAME Security.keystore_tool
  COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/security/test_convoy_security.py)
set_tests_properties(Security.keystore_tool PROPERTIES LABELS "unit;security" TIMEOUT 180)

set(convoy_security_tests
  secured_launch_converges_like_the_plain_one
  unauthenticated_participant_gets_nothing_and_changes_nothing
  authenticated_agent_cannot_act_for_another_robot
  bad_credentials_are_refused_with_a_clear_cause
  read_only_identities_cannot_write
  a_flood_leaves_the_convoy_converging_and_memory_bounded
)
foreach(name IN LISTS convoy_security_tests)
  add_test(NAME Security.${name}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/security_tests.py
            ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR}/deploy/scenarios
            ${CMAKE_SOURCE_DIR}/security/convoy_security.py ${name})
  set_tests_properties(Security.${name} PROPERTIES
    LABELS "integration;security" TIMEOUT 420 RUN_SERIAL TRUE)
endforeach()
