# convoy::physics: the true physics of the robots (model plant, Bullet plant, pose sensor) and
# their config structs. No DDS, no clock. The plant process (plant/) links this library.
add_library(convoy_physics
  src/bullet_config.cpp
  src/bullet_plant.cpp
  src/model_plant.cpp
  src/plant_base.cpp
  src/pose_sensor.cpp
)
add_library(convoy::physics ALIAS convoy_physics)
target_include_directories(convoy_physics PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
# Bullet stays out of the public header (pimpl): private dependency. Its include directories
# come from an imported target, hence are SYSTEM: -Werror applies to our code only.
target_link_libraries(convoy_physics PUBLIC convoy::control PRIVATE PkgConfig::BULLET)
target_compile_features(convoy_physics PUBLIC cxx_std_20)
convoy_strict_warnings(convoy_physics)
install(TARGETS convoy_physics EXPORT convoyTargets ARCHIVE DESTINATION lib)
install(DIRECTORY include/ DESTINATION include)
