# JavaScript libraries for the tests that read convoy's files with other projects' code
# (package.json; versions pinned by package-lock.json): fetched from the npm registry at build
# time into BUILD/js/node_modules, never committed. The scripts are copied beside them so that
# Node.js resolves their imports there. deploy/setup installs node and npm when missing.
find_program(CONVOY_NPM npm REQUIRED)
find_program(CONVOY_NODE node REQUIRED)
set(js_dir ${CMAKE_BINARY_DIR}/js)
set(js_scripts mcap_read.mjs screenshot.mjs view_client.mjs)
set(js_copied)
foreach(script ${js_scripts})
  configure_file(${script} ${js_dir}/${script} COPYONLY)
  list(APPEND js_copied ${js_dir}/${script})
endforeach()
add_custom_command(
  OUTPUT ${js_dir}/node_modules/.package-lock.json
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/package.json
          ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json ${js_dir}
  COMMAND ${CONVOY_NPM} ci --no-audit --no-fund --loglevel=error
  DEPENDS package.json package-lock.json
  WORKING_DIRECTORY ${js_dir}
  COMMENT "npm ci: the tests' JavaScript libraries (tests/js/package.json) into ${js_dir}"
  VERBATIM)
add_custom_target(convoy_js_test_deps ALL DEPENDS ${js_dir}/node_modules/.package-lock.json)
set(CONVOY_JS_DIR ${js_dir} PARENT_SCOPE)
