aerograd_test_folder(LIBS aerograd::rl)
