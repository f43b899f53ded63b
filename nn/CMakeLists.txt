aerograd_library(nn SOURCES checkpoint.cpp file_io.cpp init.cpp mlp.cpp optim.cpp safetensors.cpp
  DEPS aerograd::autograd aerograd::random
  PRIVATE_DEPS nlohmann_json::nlohmann_json
  INTERNAL_HEADERS header_json.hpp)
