# aerograd_library(NAME SOURCES... DEPS... [PRIVATE_DEPS...] [INTERNAL_HEADERS...]): one library
# folder = one target, aerograd_NAME with alias aerograd::NAME, its headers
# installed under include/aerograd/NAME/ (users write
# #include <aerograd/NAME/header.hpp>, the include root comes with
# aerograd::flags) except the INTERNAL_HEADERS, which only its own sources
# include. Its own export file, aerograd-NAME-targets.cmake, makes it a
# component of find_package(aerograd). PRIVATE_DEPS are header-only packages
# only its sources use: needed to build it, not by its users, so the package
# does not ask for them.
function(aerograd_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS;INTERNAL_HEADERS" ${ARGN})
  add_library(aerograd_${name} ${ARG_SOURCES})
  add_library(aerograd::${name} ALIAS aerograd_${name})
  set_target_properties(aerograd_${name} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME aerograd_${name})
  target_link_libraries(aerograd_${name} PUBLIC aerograd_flags ${ARG_DEPS})
  foreach(dep IN LISTS ARG_PRIVATE_DEPS)
    target_link_libraries(aerograd_${name} PRIVATE $<BUILD_INTERFACE:${dep}>)
  endforeach()
  aerograd_install_component(${name})
  set(excluded "")
  foreach(header IN LISTS ARG_INTERNAL_HEADERS)
    list(APPEND excluded PATTERN ${header} EXCLUDE)
  endforeach()
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/aerograd/${name}
    FILES_MATCHING PATTERN "*.hpp" ${excluded})
endfunction()

# The target aerograd_NAME and its export file, for the package's components.
function(aerograd_install_component name)
  install(TARGETS aerograd_${name} EXPORT aerograd_${name}_targets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(EXPORT aerograd_${name}_targets NAMESPACE aerograd:: FILE aerograd-${name}-targets.cmake
    DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/aerograd)
endfunction()
