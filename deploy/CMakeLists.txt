# Deployment: what `cmake --install` and the Debian package put on a robot computer or a base
# station (docs/packaging.md). Scenarios, example robot files and the DDS profiles go to
# PREFIX/share/convoy; the CMake package (find_package(convoy), convoy::control and the other
# exported libraries) to PREFIX/lib/cmake/convoy; the example configs and the systemd units to
# /etc/convoy and /lib/systemd/system when PREFIX is /usr (the package), else under PREFIX.
# `cpack -G DEB` in the build folder (or the target `package`) makes the package; nothing here
# runs in a normal build.
include(CMakePackageConfigHelpers)

set(convoy_share_dir share/convoy)
install(DIRECTORY scenarios/ DESTINATION ${convoy_share_dir}/scenarios
  FILES_MATCHING PATTERN "*.pbtxt")
install(FILES robots/robot.pbtxt robots/robot-odrive.pbtxt
  DESTINATION ${convoy_share_dir}/robots)
# The Python tools `convoy report` and `convoy security` run (the launcher looks for them here,
# beside its bin, when the source tree it was built from is not there), laid out as in the
# repository so that their relative imports hold, and the generated *_pb2.py they read with.
install(FILES ${PROJECT_SOURCE_DIR}/report/run_report.py ${PROJECT_SOURCE_DIR}/report/sweep_report.py
  DESTINATION ${convoy_share_dir}/report)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/report/convoy_report
  DESTINATION ${convoy_share_dir}/report FILES_MATCHING PATTERN "*.py")
install(FILES ${PROJECT_SOURCE_DIR}/idl/record/read_record.py
  DESTINATION ${convoy_share_dir}/idl/record)
install(FILES ${PROJECT_SOURCE_DIR}/security/convoy_security.py
  DESTINATION ${convoy_share_dir}/security)
install(FILES ${CMAKE_BINARY_DIR}/python/record_pb2.py ${CMAKE_BINARY_DIR}/python/scenario_pb2.py
  DESTINATION ${convoy_share_dir}/python)

# The CMake package: the exported libraries keep the names of their aliases (convoy::control,
# not convoy::convoy_control).
foreach(name control physics domain idl dds scenario record)
  set_target_properties(convoy_${name} PROPERTIES EXPORT_NAME ${name})
endforeach()
install(EXPORT convoyTargets NAMESPACE convoy:: DESTINATION lib/cmake/convoy)
configure_package_config_file(cmake/convoyConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/convoyConfig.cmake INSTALL_DESTINATION lib/cmake/convoy)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/convoyConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/convoyConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/convoyConfigVersion.cmake DESTINATION lib/cmake/convoy)

# System files: under / for the package (PREFIX /usr), under PREFIX otherwise (a test prefix).
set(convoy_etc_files
  ${CMAKE_CURRENT_SOURCE_DIR}/robots/robot.pbtxt
  ${CMAKE_CURRENT_SOURCE_DIR}/robots/robot-odrive.pbtxt
  ${CMAKE_CURRENT_SOURCE_DIR}/robots/mocap.pbtxt
  ${CMAKE_CURRENT_SOURCE_DIR}/etc/supervisor.env
  ${CMAKE_CURRENT_SOURCE_DIR}/etc/discovery.env)
set(convoy_units
  ${CMAKE_CURRENT_SOURCE_DIR}/systemd/convoy-agent@.service
  ${CMAKE_CURRENT_SOURCE_DIR}/systemd/convoy-driver@.service
  ${CMAKE_CURRENT_SOURCE_DIR}/systemd/convoy-mocap.service
  ${CMAKE_CURRENT_SOURCE_DIR}/systemd/convoy-supervisor.service
  ${CMAKE_CURRENT_SOURCE_DIR}/systemd/convoy-discovery.service)
install(CODE "
  if(CMAKE_INSTALL_PREFIX STREQUAL \"/usr\")
    set(convoy_root \"\")
  else()
    set(convoy_root \"\${CMAKE_INSTALL_PREFIX}\")
  endif()
  file(INSTALL ${convoy_etc_files} DESTINATION \"\${convoy_root}/etc/convoy\"
    PERMISSIONS OWNER_READ OWNER_WRITE GROUP_READ WORLD_READ)
  file(INSTALL ${convoy_units} DESTINATION \"\${convoy_root}/lib/systemd/system\"
    PERMISSIONS OWNER_READ OWNER_WRITE GROUP_READ WORLD_READ)
")

# Debian: copyright and changelog (gzip -9n: reproducible), maintainer scripts, conffiles.
set(convoy_debian_dir ${CMAKE_CURRENT_BINARY_DIR}/debian)
file(MAKE_DIRECTORY ${convoy_debian_dir})
configure_file(debian/changelog.in ${convoy_debian_dir}/changelog @ONLY)
execute_process(COMMAND gzip -9nf ${convoy_debian_dir}/changelog RESULT_VARIABLE convoy_gzip)
if(NOT convoy_gzip EQUAL 0)
  message(FATAL_ERROR "gzip of the Debian changelog failed: ${convoy_gzip}")
endif()
install(FILES debian/copyright ${PROJECT_SOURCE_DIR}/README.md
  ${PROJECT_SOURCE_DIR}/docs/packaging.md DESTINATION share/doc/convoy)
install(FILES ${convoy_debian_dir}/changelog.gz DESTINATION share/doc/convoy
  RENAME changelog.Debian.gz)
set(convoy_conffiles "")
foreach(file IN LISTS convoy_etc_files)
  get_filename_component(name ${file} NAME)
  string(APPEND convoy_conffiles "/etc/convoy/${name}\n")
endforeach()
file(WRITE ${convoy_debian_dir}/conffiles "${convoy_conffiles}")
configure_file(debian/postinst ${convoy_debian_dir}/postinst COPYONLY)
configure_file(debian/postrm ${convoy_debian_dir}/postrm COPYONLY)

# CPack: one package, `convoy` (every executable, the units, the configs, and the static
# libraries with their headers and CMake package: small, and one package keeps a robot
# computer's install to one file). Its Depends are computed by dpkg-shlibdeps from the
# executables, plus adduser for the maintainer scripts.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME convoy)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_VENDOR "convoy")
set(CPACK_PACKAGE_CONTACT "convoy maintainers <convoy@example.org>")  # a placeholder address
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
  "leader-follower formations of omnidirectional robots on DDS")
set(CPACK_PACKAGE_DESCRIPTION "Leader-follower convoys of omnidirectional mobile robots with a GPIO
observer and an ADRC controller (Ramirez-Neria et al. 2023) on Fast DDS:
the agent, motor-board driver, motion-capture bridge, supervisor and
discovery services (systemd units), the simulator and launcher (convoy),
example configurations and scenarios.")
set(CPACK_DEBIAN_PACKAGE_RELEASE 1)  # a Debian revision: the package is not native
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser")
# Not shared libraries, so not computed: what `convoy report` and `convoy security` run.
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS
  "fastdds-tools, python3, python3-matplotlib, python3-protobuf, openssl")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
  "${convoy_debian_dir}/conffiles;${convoy_debian_dir}/postinst;${convoy_debian_dir}/postrm")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_STRIP_FILES ON)
set(CPACK_SET_DESTDIR ON)  # the /etc and /lib/systemd files of the install(CODE) above
set(CPACK_INSTALL_PREFIX /usr)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
include(CPack)
