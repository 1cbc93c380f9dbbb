# convoy::supervisor: formation assignment and re-chaining, and when to re-send an assignment
# (pure), and the supervisor process.
add_library(convoy_supervisor
  src/assignment_resender.cpp
  src/formation_plan.cpp
)
add_library(convoy::supervisor ALIAS convoy_supervisor)
target_include_directories(convoy_supervisor PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(convoy_supervisor PUBLIC convoy::domain)
convoy_strict_warnings(convoy_supervisor)
add_subdirectory(app)
