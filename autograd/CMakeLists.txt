aerograd_library(autograd SOURCES ops.cpp gradcheck.cpp DEPS Eigen3::Eigen aerograd::random)
