# convoy::domain: the plain structs and enums the wire messages, the run records and the
# processes share (Role, Assignment, ...), each enum with one string table. No DDS, no
# protobuf: the conversions to those live in convoy::convert (idl/convert).
add_library(convoy_domain src/enums.cpp)
add_library(convoy::domain ALIAS convoy_domain)
target_include_directories(convoy_domain PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(convoy_domain PUBLIC convoy::control)
target_compile_features(convoy_domain PUBLIC cxx_std_20)
convoy_strict_warnings(convoy_domain)
install(TARGETS convoy_domain EXPORT convoyTargets ARCHIVE DESTINATION lib)
install(DIRECTORY include/ DESTINATION include)
