aerograd_bench(bench_env SOURCES bench_env.cpp LIBS aerograd::env)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_astar.cpp)
  aerograd_bench(bench_astar SOURCES bench_astar.cpp LIBS aerograd::env)
endif()
