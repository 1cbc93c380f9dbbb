cmake_minimum_required(VERSION 3.25)
project(convoy VERSION 0.1.0 LANGUAGES CXX)

# Leader-follower formations of omnidirectional robots on DDS (Ramirez-Neria et al. 2023).
# One role per top-level folder, and dependencies point one way (docs/architecture.md; the
# test tests/layout/folder_stack.py fails on a cycle):
#   control <- physics <- idl <- run <- agents, supervisor, plant, recorder <- launcher

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(CONVOY_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
include(CTest)  # defines BUILD_TESTING (ON by default)

# Warnings are errors in our code; generated code (protoc, fastddsgen) gets no -Werror.
function(convoy_strict_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Werror)
endfunction()

if(CONVOY_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# The libFuzzer tree (clang only) that tests/fuzz/run_fuzz.sh configures in BUILD/fuzz: every
# library gets coverage instrumentation and ASan + UBSan (UB aborts), and tests/fuzz defines the
# fuzz executables instead of its ctest entries. Not for the main (GCC) build.
option(CONVOY_FUZZ "Build the libFuzzer targets of tests/fuzz (clang)" OFF)
if(CONVOY_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "CONVOY_FUZZ needs clang++ (libFuzzer), got ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Protobuf REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)

# In layer order: a folder only uses the ones above it in this list.
add_subdirectory(control)     # the paper's mathematics, Eigen only
add_subdirectory(physics)     # the simulated robots: model plant, Bullet plant, pose sensor
add_subdirectory(idl)         # the contract: schemas, domain structs, conversions, DDS edge
add_subdirectory(run)         # what a run is: indices, summary, CSV, record
add_subdirectory(agents)      # convoy-agent
add_subdirectory(supervisor)  # convoy-supervisor, convoy ctl
add_subdirectory(view)        # the live view (Foxglove WebSocket protocol, built-in page)
add_subdirectory(plant)       # convoy-plant
add_subdirectory(recorder)    # convoy-record
add_subdirectory(launcher)    # the convoy command line: sim, launch, ctl, report
add_subdirectory(deploy)      # install layout, CMake package, systemd units, Debian package (CPack)

if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
  add_subdirectory(tests)
endif()
