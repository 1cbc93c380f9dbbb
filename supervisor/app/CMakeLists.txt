# convoy::supervisor_app: the supervisor process (SupervisorApp: DDS edge around the pure
# HealthMonitor and FormationPlan) and the `convoy ctl` client functions; the executable
# convoy-supervisor.
add_library(convoy_supervisor_app
  src/ctl.cpp
  src/health_monitor.cpp
  src/supervisor_app.cpp
)
add_library(convoy::supervisor_app ALIAS convoy_supervisor_app)
target_include_directories(convoy_supervisor_app PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(convoy_supervisor_app
  PUBLIC convoy::supervisor convoy::scenario convoy::dds CLI11::CLI11
  PRIVATE convoy::dds_convert)
convoy_strict_warnings(convoy_supervisor_app)

add_executable(convoy-supervisor src/supervisor_main.cpp)
target_link_libraries(convoy-supervisor PRIVATE convoy::supervisor_app CLI11::CLI11)
convoy_strict_warnings(convoy-supervisor)
install(TARGETS convoy-supervisor RUNTIME DESTINATION bin)

# The tests live in tests/supervisor_app. tests/CMakeLists.txt adds only the areas it lists, so
# unless it has added them by the end of the configure, include them from the top-level
# directory then (GTest is found there by that time; deferred calls may not add_subdirectory).
function(convoy_supervisor_app_add_tests)
  if(BUILD_TESTING AND NOT TARGET convoy_supervisor_app_tests)
    include(GoogleTest)
    include(${PROJECT_SOURCE_DIR}/tests/supervisor_app/supervisor_app_tests.cmake)
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL convoy_supervisor_app_add_tests)
