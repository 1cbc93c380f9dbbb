# Tests: one subfolder per area, each owning its CMakeLists.txt. Labels: unit, property,
# integration (multi-process, own DDS domain, hard timeout), bench (not run by default).
include(GoogleTest)
add_subdirectory(support)
foreach(area purity control scenario plant dds agents supervisor plant_app agents_app supervisor_app sim record record_app report integration bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
