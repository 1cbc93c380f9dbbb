# The one-way stack of top-level folders (docs/architecture.md): no include cycle between
# folders, no include of a peer or a higher folder. The second test proves the check can fail:
# the same tree with control/ pretending to include the launcher must be refused.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME Layout.folders_form_a_one_way_stack
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/folder_stack.py ${PROJECT_SOURCE_DIR})
add_test(NAME Layout.an_added_cycle_fails_the_check
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/folder_stack.py ${PROJECT_SOURCE_DIR}
          --inject control/src/gpio.cpp:convoy/launcher/launch.hpp)
set_tests_properties(Layout.folders_form_a_one_way_stack Layout.an_added_cycle_fails_the_check
  PROPERTIES LABELS unit TIMEOUT 60)
set_tests_properties(Layout.an_added_cycle_fails_the_check PROPERTIES
  PASS_REGULAR_EXPRESSION "control/ includes launcher/, which is above it")
# Every committed XML file parses as strict XML (the Fast DDS profiles most of all).
add_test(NAME Layout.xml_files_are_well_formed
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/xml_well_formed.py ${PROJECT_SOURCE_DIR})
set_tests_properties(Layout.xml_files_are_well_formed PROPERTIES LABELS unit TIMEOUT 60)
# Every committed Python file compiles (scripts no test runs, such as the benchmarks, included);
# the second test proves the check can fail on a file with a syntax error.
add_test(NAME Layout.python_files_compile
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python_compiles.py ${PROJECT_SOURCE_DIR})
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/not_python.py "def broken(:\n")
add_test(NAME Layout.a_syntax_error_fails_the_python_check
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python_compiles.py ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/not_python.py)
set_tests_properties(Layout.python_files_compile Layout.a_syntax_error_fails_the_python_check
  PROPERTIES LABELS unit TIMEOUT 60)
set_tests_properties(Layout.a_syntax_error_fails_the_python_check PROPERTIES
  PASS_REGULAR_EXPRESSION "not_python.py:1: ")
