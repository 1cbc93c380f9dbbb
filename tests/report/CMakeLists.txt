# `convoy report` (report/run_report.py and its package report/convoy_report): the figures and
# report.md from the records of two short `convoy sim` runs (GPIO-ADRC and sliding mode),
# compared and alone, --csv, and `convoy sim --report`; a short exp2-incline run on the Bullet
# plant for the 3D figure. ReportUnits: the package's arithmetic (indices, platform geometry,
# scenario text) with matplotlib blocked. ReportIndicesMatchSim: indices.py against the C++.
# The report needs matplotlib, numpy and google.protobuf (Debian: python3-matplotlib,
# python3-protobuf, for /usr/bin/python3, which `convoy report` runs); the tests run with it too.
find_program(convoy_report_python NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT convoy_report_python)
  message(WARNING "tests/report: /usr/bin/python3 not found; the Report tests are not added")
  return()
endif()
# record_pb2.py and scenario_pb2.py (convoy_record_python, convoy_scenario_python) are in ALL.
add_test(NAME ReportUnits
  COMMAND ${convoy_report_python} ${CMAKE_CURRENT_SOURCE_DIR}/test_report_units.py
          --python-dir ${CMAKE_BINARY_DIR}/python)
set_tests_properties(ReportUnits PROPERTIES LABELS unit TIMEOUT 60)
# indices.py against the C++ (summary.json) on the records of short `convoy sim` runs.
add_test(NAME ReportIndicesMatchSim
  COMMAND ${convoy_report_python} ${CMAKE_CURRENT_SOURCE_DIR}/test_indices_vs_sim.py
          --convoy $<TARGET_FILE:convoy>
          --scenario ${CMAKE_SOURCE_DIR}/deploy/scenarios/paper-sim.pbtxt
          --loss-scenario ${CMAKE_SOURCE_DIR}/deploy/scenarios/convoy-10-loss.pbtxt
          --python-dir ${CMAKE_BINARY_DIR}/python)
set_tests_properties(ReportIndicesMatchSim PROPERTIES LABELS unit TIMEOUT 120)
add_test(NAME ReportConvoyReport
  COMMAND ${convoy_report_python} ${CMAKE_CURRENT_SOURCE_DIR}/test_report.py
          --convoy $<TARGET_FILE:convoy>
          --scenario ${CMAKE_SOURCE_DIR}/deploy/scenarios/paper-sim.pbtxt
          --incline-scenario ${CMAKE_SOURCE_DIR}/deploy/scenarios/exp2-incline.pbtxt
          --report-script ${CMAKE_SOURCE_DIR}/report/run_report.py
          --python-dir ${CMAKE_BINARY_DIR}/python)
set_tests_properties(ReportConvoyReport PROPERTIES LABELS unit TIMEOUT 300)
# The report of a record that convoy-record wrote during a `convoy launch` (processes on a DDS
# domain the launcher claims host-wide); serial, as the launch tests are.
add_test(NAME ReportOnALaunchRecord
  COMMAND ${convoy_report_python} ${CMAKE_CURRENT_SOURCE_DIR}/test_report.py --launch
          --convoy $<TARGET_FILE:convoy>
          --scenario ${CMAKE_SOURCE_DIR}/deploy/scenarios/paper-sim.pbtxt
          --incline-scenario ${CMAKE_SOURCE_DIR}/deploy/scenarios/exp2-incline.pbtxt
          --report-script ${CMAKE_SOURCE_DIR}/report/run_report.py
          --python-dir ${CMAKE_BINARY_DIR}/python)
set_tests_properties(ReportOnALaunchRecord PROPERTIES LABELS integration TIMEOUT 300
                     RUN_SERIAL TRUE)
