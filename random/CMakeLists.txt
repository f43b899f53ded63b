# Header-only: the project's own generator and transforms (see rng.hpp).
add_library(aerograd_random INTERFACE)
add_library(aerograd::random ALIAS aerograd_random)
set_target_properties(aerograd_random PROPERTIES EXPORT_NAME random)
target_link_libraries(aerograd_random INTERFACE aerograd_flags)
aerograd_install_component(random)
install(FILES rng.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/aerograd/random)
