# Example drivers. Each folder also builds standalone against an installed capsim.
add_subdirectory(capsim)
install(TARGETS capsim_driver RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
