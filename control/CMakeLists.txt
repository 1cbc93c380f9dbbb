# convoy::control: the paper's mathematics, Eigen only (no DDS, no Bullet, no clock, no I/O).
add_library(convoy_control
  src/controller.cpp
  src/formation.cpp
  src/gpio.cpp
  src/omni_model.cpp
  src/trajectory.cpp
)
add_library(convoy::control ALIAS convoy_control)
target_include_directories(convoy_control PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(convoy_control PUBLIC Eigen3::Eigen)
target_compile_features(convoy_control PUBLIC cxx_std_20)
convoy_strict_warnings(convoy_control)
install(TARGETS convoy_control EXPORT convoyTargets ARCHIVE DESTINATION lib)
install(DIRECTORY include/ DESTINATION include)
