# Unit and property tests of convoy::plant (model plant, Bullet plant, pose sensor).
add_executable(convoy_plant_tests
  allocation_test.cpp
  bullet_plant_test.cpp
  model_plant_test.cpp
  pose_sensor_test.cpp
)
# Bullet directly only for its allocator hook in allocation_test.cpp (SYSTEM include dirs).
target_link_libraries(convoy_plant_tests PRIVATE convoy::plant convoy_test_allocation_counter PkgConfig::BULLET GTest::gtest_main)
convoy_strict_warnings(convoy_plant_tests)
# The prefix lets `ctest -R Plant` select every test of this binary.
gtest_discover_tests(convoy_plant_tests TEST_PREFIX "Plant." PROPERTIES LABELS unit)
