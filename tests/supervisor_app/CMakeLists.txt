# convoy::supervisor_app tests (see supervisor_app_tests.cmake).
include(${CMAKE_CURRENT_SOURCE_DIR}/supervisor_app_tests.cmake)
