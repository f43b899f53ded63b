cmake_minimum_required(VERSION 3.20)
project(aerograd_autograd_consumer LANGUAGES CXX)
# The autograd component alone: consumer_test.sh configures this with
# nlohmann-json and Boost hidden, so it shows that only Eigen is needed.
find_package(aerograd REQUIRED COMPONENTS autograd)
add_executable(autograd_consumer main.cpp)
target_link_libraries(autograd_consumer PRIVATE aerograd::autograd)
