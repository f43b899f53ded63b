aerograd_test_folder(LIBS aerograd::nn nlohmann_json::nlohmann_json)  # test_safetensors reads headers as JSON
