# convoy::plant_app: the plant process `convoy-plant` (DDS edge around convoy::physics): PlantApp
# (lockstep and real-time loops, run figures as `convoy sim`), its LockstepScheduler and its
# command line as `convoy launch` writes it (PlantCommandLine).
add_library(convoy_plant_app
  src/lockstep_scheduler.cpp
  src/plant_app.cpp
  src/plant_command_line.cpp
  src/plant_edge.cpp
  src/plant_loop.cpp
  src/plant_realtime.cpp
  src/realtime_pacer.cpp
  src/ros2_mirror.cpp
  src/simulated_boards.cpp
)
add_library(convoy::plant_app ALIAS convoy_plant_app)
target_include_directories(convoy_plant_app PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(convoy_plant_app
  PUBLIC convoy::physics convoy::run convoy::scenario convoy::dds convoy::view
  PRIVATE convoy::convert convoy::driver_protocol convoy::ros2_idl CLI11::CLI11 Threads::Threads)
target_compile_features(convoy_plant_app PUBLIC cxx_std_20)
convoy_strict_warnings(convoy_plant_app)

add_executable(convoy-plant src/convoy_plant_main.cpp)
target_link_libraries(convoy-plant PRIVATE convoy::plant_app CLI11::CLI11)
convoy_strict_warnings(convoy-plant)
install(TARGETS convoy-plant RUNTIME DESTINATION bin)

