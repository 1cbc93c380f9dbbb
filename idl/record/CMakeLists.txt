# convoy::record: the crash-safe run record (record.proto framed as magic + [length][CRC-32]
# [payload] entries), its writer and reader. protoc runs at build time into the build tree; the
# generated code is compiled in its own object library without our -Werror. Unlike
# convoy::scenario, the protobuf messages are this library's public API (callers fill them).
set(record_proto ${CMAKE_CURRENT_SOURCE_DIR}/record.proto)
cmake_path(GET CMAKE_CURRENT_SOURCE_DIR PARENT_PATH idl_dir)
set(record_generated_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(record_generated
  ${record_generated_dir}/record/record.pb.h
  ${record_generated_dir}/record/record.pb.cc)
add_custom_command(
  OUTPUT ${record_generated}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${record_generated_dir}
  COMMAND protobuf::protoc --cpp_out=${record_generated_dir} -I ${idl_dir} ${record_proto}
  DEPENDS ${record_proto} protobuf::protoc
  COMMENT "protoc: record/record.proto"
  VERBATIM)

add_library(convoy_record_proto OBJECT ${record_generated})
target_include_directories(convoy_record_proto PUBLIC
  $<BUILD_INTERFACE:${record_generated_dir}>)
target_link_libraries(convoy_record_proto PUBLIC protobuf::libprotobuf)
set_target_properties(convoy_record_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(convoy_record_proto PRIVATE -w)

add_library(convoy_record
  src/crc32.cpp
  src/mcap_record.cpp
  src/mcap_writer.cpp
  src/record_io.cpp
  $<TARGET_OBJECTS:convoy_record_proto>)
add_library(convoy::record ALIAS convoy_record)
target_include_directories(convoy_record
  PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:include>)
# SYSTEM: protobuf's generated headers are not held to our warning flags (ours or consumers').
target_include_directories(convoy_record SYSTEM PUBLIC
  $<BUILD_INTERFACE:${record_generated_dir}>)
target_link_libraries(convoy_record PUBLIC protobuf::libprotobuf)
target_compile_definitions(convoy_record PRIVATE CONVOY_VERSION="${PROJECT_VERSION}")
target_compile_features(convoy_record PUBLIC cxx_std_20)
convoy_strict_warnings(convoy_record)
install(TARGETS convoy_record EXPORT convoyTargets ARCHIVE DESTINATION lib)
install(DIRECTORY include/ DESTINATION include)

# record_pb2.py for read_record.py and `convoy report`, in the build tree only.
convoy_proto_python(convoy_record_python ${record_proto})
