# Shared test support. An OBJECT library, so that the replaced operator new/delete are always
# linked into the binaries that use it (a static library's object would only be pulled in on
# demand).
add_library(convoy_test_allocation_counter OBJECT allocation_counter.cpp)
target_include_directories(convoy_test_allocation_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
convoy_strict_warnings(convoy_test_allocation_counter)

# A project program as a test's child process (child_process.hpp), header only.
add_library(convoy_test_child_process INTERFACE)
target_include_directories(convoy_test_child_process INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
