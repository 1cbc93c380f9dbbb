add_test(NAME control_is_pure_eigen
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_control_purity.sh ${CMAKE_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/standalone)
set_tests_properties(control_is_pure_eigen PROPERTIES LABELS unit TIMEOUT 300)
