# convoy::domain and convoy::convert: every enum's string table and its wire and record forms,
# round trip and exhaustive (a value added to an enum without its conversions fails here); the
# run events' repeat filter (EventRepeats).
add_executable(convoy_domain_tests enums_test.cpp event_repeats_test.cpp)
target_link_libraries(convoy_domain_tests PRIVATE convoy::domain convoy::convert GTest::gtest_main)
convoy_strict_warnings(convoy_domain_tests)
gtest_discover_tests(convoy_domain_tests PROPERTIES LABELS unit)
