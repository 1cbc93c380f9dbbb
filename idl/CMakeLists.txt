# idl: the wire contract. Scenario schema + loader here; DDS types in dds/ (owned separately).
add_subdirectory(scenario)
add_subdirectory(record)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/dds/CMakeLists.txt)
  add_subdirectory(dds)
endif()
