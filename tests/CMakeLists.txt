# Tests: one subfolder per area, each owning its CMakeLists.txt. Labels: unit, property,
# integration (multi-process, own DDS domain, hard timeout), distributed (--hosts netns: root,
# network namespaces and faults), bench (not run by default).
include(GoogleTest)
add_subdirectory(support)
add_subdirectory(js)  # the npm libraries of the JavaScript-side tests (CONVOY_JS_DIR)
# One folder per area, in the layer order of the code they test.
foreach(area layout purity control physics domain scenario record dds supervisor
             plant_app agents_app driver driver_app mocap mocap_app supervisor_app recorder sim launcher report view integration security distributed
             bench)
  add_subdirectory(${area})
endforeach()
add_subdirectory(packaging)  # install/export, the Debian package, the systemd units, sd_notify
add_subdirectory(fuzz)  # libFuzzer targets (label fuzz), built with clang by run_fuzz.sh
