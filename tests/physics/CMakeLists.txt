# Unit and property tests of convoy::physics (model plant, Bullet plant, pose sensor).
add_executable(convoy_physics_tests
  allocation_test.cpp
  bullet_plant_test.cpp
  model_plant_test.cpp
  pose_sensor_test.cpp
)
# Bullet directly only for its allocator hook in allocation_test.cpp (SYSTEM include dirs).
target_link_libraries(convoy_physics_tests PRIVATE convoy::physics convoy_test_allocation_counter PkgConfig::BULLET GTest::gtest_main)
convoy_strict_warnings(convoy_physics_tests)
# The prefix lets `ctest -R Physics` select every test of this binary.
gtest_discover_tests(convoy_physics_tests TEST_PREFIX "Physics." PROPERTIES LABELS unit)
