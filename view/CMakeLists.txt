# convoy::view: the live view of a run over the Foxglove WebSocket protocol (Boost.Beast) with
# the built-in page (web/, embedded at build time); used by the plant process (`convoy launch
# --view`). Depends on the run's sink interface and the pure control code, not on DDS.
find_package(Boost 1.74 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
set(web_files ${CMAKE_CURRENT_SOURCE_DIR}/web/index.html ${CMAKE_CURRENT_SOURCE_DIR}/web/view.js)
set(web_assets ${CMAKE_CURRENT_BINARY_DIR}/generated/web_assets.cpp)
add_custom_command(
  OUTPUT ${web_assets}
  COMMAND ${CMAKE_COMMAND} -DWEB_DIR=${CMAKE_CURRENT_SOURCE_DIR}/web -DOUTPUT=${web_assets}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  DEPENDS ${web_files} ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  COMMENT "embedding the view page (view/web)"
  VERBATIM)

add_library(convoy_view
  src/convoy_view.cpp
  src/foxglove_server.cpp
  ${web_assets})
add_library(convoy::view ALIAS convoy_view)
target_include_directories(convoy_view PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(convoy_view
  PUBLIC convoy::run
  PRIVATE convoy::control Boost::headers nlohmann_json::nlohmann_json Threads::Threads)
target_compile_features(convoy_view PUBLIC cxx_std_20)
convoy_strict_warnings(convoy_view)
