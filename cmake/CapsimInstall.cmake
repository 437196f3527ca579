install(EXPORT capsimTargets NAMESPACE capsim:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/capsim)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/capsimConfig.cmake.in
  ${CMAKE_BINARY_DIR}/capsimConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/capsim)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/capsimConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/capsimConfig.cmake ${CMAKE_BINARY_DIR}/capsimConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/capsim)
