# A real one-node Slurm on localhost running a tiny study as a job array
# (scripts/slurm/start.sh). Skipped, not failed, without root or Slurm.
# RUN_SERIAL: the node hands out every core of the machine to the array tasks.
add_test(NAME slurm.sweep_job_array
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/scratch)
set_tests_properties(slurm.sweep_job_array PROPERTIES LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT 600 RUN_SERIAL TRUE)
