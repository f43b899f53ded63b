aerograd_test_folder(LIBS aerograd_cli)
# test_cli runs the built tool as a subprocess.
if(TARGET test_cli AND TARGET aerograd)
  add_dependencies(test_cli aerograd)
endif()
