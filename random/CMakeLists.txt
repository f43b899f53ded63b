# Header-only: the project's own generator and transforms (see rng.hpp).
add_library(aerograd_random INTERFACE)
add_library(aerograd::random ALIAS aerograd_random)
set_target_properties(aerograd_random PROPERTIES EXPORT_NAME random)
target_include_directories(aerograd_random INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/aerograd>)
target_link_libraries(aerograd_random INTERFACE aerograd_flags)
install(TARGETS aerograd_random EXPORT aerogradTargets)
install(FILES rng.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/aerograd/random)
