# aerograd_library(NAME SOURCES... DEPS...): one library folder = one target,
# aerograd_NAME with alias aerograd::NAME, headers installed under
# include/aerograd/NAME/ so that users write #include <NAME/header.hpp>.
function(aerograd_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(aerograd_${name} ${ARG_SOURCES})
  add_library(aerograd::${name} ALIAS aerograd_${name})
  set_target_properties(aerograd_${name} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME aerograd_${name})
  target_include_directories(aerograd_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/aerograd>)
  target_link_libraries(aerograd_${name} PUBLIC aerograd_flags ${ARG_DEPS})
  install(TARGETS aerograd_${name} EXPORT aerogradTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/aerograd/${name}
    FILES_MATCHING PATTERN "*.hpp")
endfunction()
