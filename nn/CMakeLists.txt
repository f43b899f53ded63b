aerograd_library(nn SOURCES init.cpp mlp.cpp optim.cpp safetensors.cpp
  DEPS aerograd::autograd aerograd::random nlohmann_json::nlohmann_json)
