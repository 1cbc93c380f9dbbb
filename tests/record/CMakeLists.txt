# The run record: CRC, framing, writer/reader round trip, truncation and corruption, a killed
# writer, `convoy sim --record`'s sink; and the Python reader on a file the C++ writer made.
add_executable(convoy_record_tests record_test.cpp record_sim_test.cpp)
target_link_libraries(convoy_record_tests PRIVATE convoy::record convoy::launcher GTest::gtest_main)
target_compile_definitions(convoy_record_tests PRIVATE
  CONVOY_SCENARIO_DIR="${CMAKE_SOURCE_DIR}/deploy/scenarios")
convoy_strict_warnings(convoy_record_tests)
add_dependencies(convoy_record_tests convoy_record_python)
gtest_discover_tests(convoy_record_tests PROPERTIES LABELS unit TIMEOUT 120)

# A small record file for the Python reader's test: header, ticks, events, footer, and
# optionally a cut-off tail.
add_executable(convoy_record_sample_writer sample_writer.cpp)
target_link_libraries(convoy_record_sample_writer PRIVATE convoy::record)
convoy_strict_warnings(convoy_record_sample_writer)
add_dependencies(convoy_record_tests convoy_record_sample_writer)

# The reader needs google.protobuf (Debian: python3-protobuf, for /usr/bin/python3); a python3
# found first on PATH (pyenv, a venv) may lack it, so take the first interpreter that has it.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(record_python ${Python3_EXECUTABLE})
foreach(candidate ${Python3_EXECUTABLE} /usr/bin/python3)
  execute_process(COMMAND ${candidate} -c "import google.protobuf"
                  RESULT_VARIABLE has_protobuf OUTPUT_QUIET ERROR_QUIET)
  if(has_protobuf EQUAL 0)
    set(record_python ${candidate})
    break()
  endif()
endforeach()
add_test(NAME RecordPythonReader
  COMMAND ${record_python} ${CMAKE_CURRENT_SOURCE_DIR}/test_read_record.py
          --writer $<TARGET_FILE:convoy_record_sample_writer>
          --reader ${CMAKE_SOURCE_DIR}/idl/record/read_record.py
          --python-dir ${CMAKE_BINARY_DIR}/python)
set_tests_properties(RecordPythonReader PROPERTIES LABELS unit TIMEOUT 60)
# `convoy sim` (the binary): writes DIR/run.record by default, none with --no-record.
add_test(NAME RecordConvoySimWritesRunRecord
  COMMAND ${record_python} ${CMAKE_CURRENT_SOURCE_DIR}/test_read_record.py
          --writer $<TARGET_FILE:convoy_record_sample_writer>
          --reader ${CMAKE_SOURCE_DIR}/idl/record/read_record.py
          --python-dir ${CMAKE_BINARY_DIR}/python
          --convoy $<TARGET_FILE:convoy>
          --scenario ${CMAKE_SOURCE_DIR}/deploy/scenarios/paper-sim.pbtxt)
set_tests_properties(RecordConvoySimWritesRunRecord PROPERTIES LABELS unit TIMEOUT 120)
# run.mcap (sim and launch recordings, truncated, corrupted, a killed writer) read back by
# @mcap/core and @mcap/nodejs (npm) and compared with run.record.
add_test(NAME RecordMcapReadBackByMcapCore
  COMMAND ${record_python} ${CMAKE_CURRENT_SOURCE_DIR}/mcap_readback_test.py
          --convoy $<TARGET_FILE:convoy>
          --scenario ${CMAKE_SOURCE_DIR}/deploy/scenarios/paper-sim.pbtxt
          --sample-writer $<TARGET_FILE:convoy_record_sample_writer>
          --node-dir ${CONVOY_JS_DIR}
          --reader ${CMAKE_SOURCE_DIR}/idl/record/read_record.py
          --python-dir ${CMAKE_BINARY_DIR}/python)
set_tests_properties(RecordMcapReadBackByMcapCore PROPERTIES LABELS integration TIMEOUT 300)
