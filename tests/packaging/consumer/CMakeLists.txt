# A downstream project of the installed convoy (tests/packaging/consumer_test.sh): finds the
# package by CMAKE_PREFIX_PATH only and links convoy::control.
cmake_minimum_required(VERSION 3.25)
project(convoy_consumer LANGUAGES CXX)
find_package(convoy 0.1 REQUIRED)
add_executable(convoy_consumer main.cpp)
target_link_libraries(convoy_consumer PRIVATE convoy::control)
target_compile_options(convoy_consumer PRIVATE -Wall -Wextra -Werror)
