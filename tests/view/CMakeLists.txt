# convoy::view: the agent mode from events, and the Foxglove WebSocket server's HTTP side and
# refusals over real sockets (unit);
# the protocol with the reference client is in tests/integration/view_tests.py.
add_executable(convoy_view_tests convoy_view_test.cpp foxglove_server_test.cpp)
target_link_libraries(convoy_view_tests PRIVATE convoy::view GTest::gtest_main)
convoy_strict_warnings(convoy_view_tests)
gtest_discover_tests(convoy_view_tests PROPERTIES LABELS unit TIMEOUT 30)
