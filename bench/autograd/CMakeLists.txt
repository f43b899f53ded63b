aerograd_bench(bench_gemm SOURCES bench_gemm.cpp LIBS aerograd::autograd)
