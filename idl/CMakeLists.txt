# idl: the contract between the processes and with their files. domain/: the plain structs
# and enums everything shares; scenario/: the scenario schema and its loader; record/: the run
# record format; dds/: the DDS types, topics and the typed edge; convert/: every conversion
# between wire messages, record messages and domain structs.

# convoy_proto_python(TARGET PROTO): PROTO's generated <stem>_pb2.py for the Python tools
# (read_record.py, convoy report), into BUILD/python only, built by TARGET (part of ALL). The
# import root is PROTO's own folder, so the module is plain `<stem>_pb2`.
function(convoy_proto_python target proto)
  cmake_path(GET proto STEM stem)
  cmake_path(GET proto PARENT_PATH proto_dir)
  set(python_dir ${CMAKE_BINARY_DIR}/python)
  add_custom_command(
    OUTPUT ${python_dir}/${stem}_pb2.py
    COMMAND ${CMAKE_COMMAND} -E make_directory ${python_dir}
    COMMAND protobuf::protoc --python_out=${python_dir} -I ${proto_dir} ${proto}
    DEPENDS ${proto} protobuf::protoc
    COMMENT "protoc: ${stem}.proto -> python/${stem}_pb2.py"
    VERBATIM)
  add_custom_target(${target} ALL DEPENDS ${python_dir}/${stem}_pb2.py)
endfunction()

add_subdirectory(domain)
add_subdirectory(scenario)
add_subdirectory(record)
add_subdirectory(dds)
add_subdirectory(ros2)  # after dds: it uses CONVOY_FASTDDSGEN
add_subdirectory(convert)
add_subdirectory(driver)
