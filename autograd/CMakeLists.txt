aerograd_library(autograd SOURCES ops.cpp gradcheck.cpp gemm.cpp DEPS Eigen3::Eigen aerograd::random)

# The xsmm GEMM backend (gemm.cpp). A build for a fixed x86-64 level asks
# libxsmm for kernels of that instruction set (AEROGRAD_XSMM_ISA = the level),
# so that its results are the same on every CPU; otherwise libxsmm generates
# for the CPU it runs on.
if(AEROGRAD_GEMM STREQUAL "xsmm")
  set(isa 0)
  if(AEROGRAD_ARCH MATCHES "^x86-64-v([234])$")
    set(isa ${CMAKE_MATCH_1})
  endif()
  target_compile_definitions(aerograd_autograd PRIVATE AEROGRAD_GEMM_XSMM=1 AEROGRAD_XSMM_ISA=${isa})
  target_link_libraries(aerograd_autograd PRIVATE Libxsmm::xsmm)
endif()
