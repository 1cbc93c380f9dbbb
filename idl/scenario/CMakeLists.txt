# convoy::scenario: the scenario schema (scenario.proto) and its validating loader.
# protoc runs at build time; the generated code lives in the build tree only and is compiled
# in its own object library, without our -Werror. Consumers see plain structs, not protobuf.
set(scenario_proto ${CMAKE_CURRENT_SOURCE_DIR}/scenario.proto)
cmake_path(GET CMAKE_CURRENT_SOURCE_DIR PARENT_PATH idl_dir)
set(scenario_generated_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
# Import root is idl/, so other schemas can `import "scenario/scenario.proto"`.
set(scenario_generated
  ${scenario_generated_dir}/scenario/scenario.pb.h
  ${scenario_generated_dir}/scenario/scenario.pb.cc)
add_custom_command(
  OUTPUT ${scenario_generated}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${scenario_generated_dir}
  COMMAND protobuf::protoc --cpp_out=${scenario_generated_dir}
          -I ${idl_dir} ${scenario_proto}
  DEPENDS ${scenario_proto} protobuf::protoc
  COMMENT "protoc: scenario/scenario.proto"
  VERBATIM)

add_library(convoy_scenario_proto OBJECT ${scenario_generated})
target_include_directories(convoy_scenario_proto PUBLIC
  $<BUILD_INTERFACE:${scenario_generated_dir}>)
target_link_libraries(convoy_scenario_proto PUBLIC protobuf::libprotobuf)
set_target_properties(convoy_scenario_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(convoy_scenario_proto PRIVATE -w)

add_library(convoy_scenario
  src/loader.cpp
  src/loader_convoy.cpp
  src/loader_hosts.cpp
  src/loader_world.cpp
  src/mocap_file.cpp
  src/overrides.cpp
  src/robot_file.cpp
  src/scenario.cpp
  $<TARGET_OBJECTS:convoy_scenario_proto>)
add_library(convoy::scenario ALIAS convoy_scenario)
target_include_directories(convoy_scenario
  PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:include>
  )
# SYSTEM: protobuf's generated headers are not held to our warning flags.
target_include_directories(convoy_scenario SYSTEM PRIVATE ${scenario_generated_dir})
# PUBLIC physics: a scenario holds the plant's and the sensor's own config structs.
target_link_libraries(convoy_scenario
  PUBLIC convoy::control convoy::physics
  PRIVATE convoy::domain protobuf::libprotobuf)
target_compile_features(convoy_scenario PUBLIC cxx_std_20)
convoy_strict_warnings(convoy_scenario)
install(TARGETS convoy_scenario EXPORT convoyTargets ARCHIVE DESTINATION lib)
install(DIRECTORY include/ DESTINATION include)

# scenario_pb2.py for `convoy report` (the scenario text a run record's header holds), in the
# build tree only, next to record_pb2.py.
convoy_proto_python(convoy_scenario_python ${scenario_proto})
