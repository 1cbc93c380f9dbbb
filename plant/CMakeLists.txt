# convoy::plant: the true physics (model plant, Bullet plant, pose sensor). No DDS, no clock.
# The plant process (DDS edge) lives elsewhere and links this library.
add_library(convoy_plant
  src/bullet_plant.cpp
  src/model_plant.cpp
  src/plant_base.cpp
  src/pose_sensor.cpp
)
add_library(convoy::plant ALIAS convoy_plant)
target_include_directories(convoy_plant PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
# Bullet stays out of the public header (pimpl): private dependency. Its include directories
# come from an imported target, hence are SYSTEM: -Werror applies to our code only.
target_link_libraries(convoy_plant PUBLIC convoy::control PRIVATE PkgConfig::BULLET)
target_compile_features(convoy_plant PUBLIC cxx_std_20)
convoy_strict_warnings(convoy_plant)
install(TARGETS convoy_plant EXPORT convoyTargets ARCHIVE DESTINATION lib)
install(DIRECTORY include/ DESTINATION include)
add_subdirectory(app)
