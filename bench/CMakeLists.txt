# aerograd_bench(NAME SOURCES ... LIBS ...): one Google Benchmark binary.
# Each binary reports in its context whether it was built with -march=native
# and which GEMM backend it runs (support/build_context.cpp).
function(aerograd_bench name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES} ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/support/build_context.cpp)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} aerograd::autograd benchmark::benchmark)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_FUNCTION_LIST_DIR})  # <support/...>
  if(AEROGRAD_ARCH STREQUAL "native")
    target_compile_definitions(${name} PRIVATE AEROGRAD_NATIVE_BUILD=1)
  else()
    target_compile_definitions(${name} PRIVATE AEROGRAD_NATIVE_BUILD=0)
  endif()
endfunction()

foreach(sub autograd nn env rl)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
