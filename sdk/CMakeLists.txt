# The SDK: the only thing a plugin compiles against. Header-only; ships a CMake package.
add_library(slvnav_sdk INTERFACE)
add_library(slvnav::sdk ALIAS slvnav_sdk)
target_include_directories(slvnav_sdk INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(slvnav_sdk INTERFACE Eigen3::Eigen)
target_compile_features(slvnav_sdk INTERFACE cxx_std_17)
set_target_properties(slvnav_sdk PROPERTIES EXPORT_NAME sdk)

include(CMakePackageConfigHelpers)
install(DIRECTORY include/slvnav DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS slvnav_sdk EXPORT slvnavTargets)
install(EXPORT slvnavTargets NAMESPACE slvnav:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/slvnav)
configure_package_config_file(cmake/slvnavConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/slvnavConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/slvnav
  PATH_VARS SLVNAV_INSTALL_PLUGIN_DIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/slvnavConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/slvnavConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/slvnavConfigVersion.cmake
  cmake/SlvnavPlugin.cmake cmake/SlvnavCheckExports.cmake cmake/slvnav_plugin_exports.map
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/slvnav)
