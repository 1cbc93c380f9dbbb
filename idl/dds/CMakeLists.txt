# convoy::idl: the DDS wire contract. convoy.idl is turned into C++ by fastddsgen at build
# time; the generated files live only in this build directory (never in the source tree,
# never committed) and are compiled with -w (they are not our code). Topic and QoS profile
# names: include/convoy/dds/topics.hpp. The thin typed DDS edge is convoy::dds (edge/).
find_program(CONVOY_FASTDDSGEN fastddsgen REQUIRED)
option(CONVOY_IDL_TYPEOBJECT
  "Also generate TypeObject code (fastddsgen -typeobject) so tools can introspect the types" OFF)

set(idl_source ${CMAKE_CURRENT_SOURCE_DIR}/convoy.idl)
# Consumers include "convoy/msg/convoy.h" and "convoy/msg/convoyPubSubTypes.h".
set(idl_generated_root ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(idl_generated_dir ${idl_generated_root}/convoy/msg)
set(idl_generated
  ${idl_generated_dir}/convoy.h
  ${idl_generated_dir}/convoy.cxx
  ${idl_generated_dir}/convoyPubSubTypes.h
  ${idl_generated_dir}/convoyPubSubTypes.cxx)
set(idl_fastddsgen_flags -replace)
if(CONVOY_IDL_TYPEOBJECT)
  list(APPEND idl_fastddsgen_flags -typeobject)
  list(APPEND idl_generated
    ${idl_generated_dir}/convoyTypeObject.h
    ${idl_generated_dir}/convoyTypeObject.cxx)
endif()

add_custom_command(
  OUTPUT ${idl_generated}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${idl_generated_dir}
  COMMAND ${CONVOY_FASTDDSGEN} ${idl_fastddsgen_flags} -d ${idl_generated_dir} ${idl_source}
  DEPENDS ${idl_source}
  COMMENT "fastddsgen: idl/dds/convoy.idl"
  VERBATIM)

add_library(convoy_idl STATIC ${idl_generated})
add_library(convoy::idl ALIAS convoy_idl)
# SYSTEM: the generated headers must not trip -Werror in the code that includes them.
target_include_directories(convoy_idl SYSTEM PUBLIC $<BUILD_INTERFACE:${idl_generated_root}>)
target_include_directories(convoy_idl PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(convoy_idl PUBLIC fastrtps fastcdr)
target_compile_features(convoy_idl PUBLIC cxx_std_20)
target_compile_options(convoy_idl PRIVATE -w)
set_target_properties(convoy_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)
if(CONVOY_IDL_TYPEOBJECT)
  target_compile_definitions(convoy_idl PUBLIC CONVOY_IDL_TYPEOBJECT=1)
endif()

install(TARGETS convoy_idl EXPORT convoyTargets ARCHIVE DESTINATION lib)
install(DIRECTORY include/ DESTINATION include)
set(idl_generated_headers ${idl_generated})
list(FILTER idl_generated_headers INCLUDE REGEX "\\.h$")
install(FILES ${idl_generated_headers} DESTINATION include/convoy/msg)

add_subdirectory(edge)
