# libFuzzer targets, built only with AEROGRAD_SANITIZE=ON (cmake/Sanitize.cmake),
# so they run under ASan + UBSan. Each also registers a bounded run with CTest
# (label "fuzz"): the committed seeds of corpus/<name>/ plus what the fuzzer
# finds in AEROGRAD_FUZZ_SECONDS; any crash, leak, sanitizer report or
# uncaught exception fails it and leaves the input in the build tree
# (fuzz/artifacts/<name>/). docs/sanitizers.md says how to run one by hand.
set(AEROGRAD_FUZZ_SECONDS 60 CACHE STRING "Seconds each fuzz target runs as a CTest test")

# aerograd_fuzzer(NAME LIBS ...): fuzz_NAME.cpp -> fuzz_NAME, test fuzz.NAME.
function(aerograd_fuzzer name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARG_LIBS})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_test(NAME fuzz.${name}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:fuzz_${name}>
            ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${CMAKE_CURRENT_BINARY_DIR} ${AEROGRAD_FUZZ_SECONDS})
  # The time limit is the fuzzer's own; this only catches a hung run.
  math(EXPR timeout "${AEROGRAD_FUZZ_SECONDS} + 120")
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT ${timeout})
endfunction()

aerograd_fuzzer(safetensors LIBS aerograd::nn)
aerograd_fuzzer(scenario LIBS aerograd::env nlohmann_json::nlohmann_json)
if(TARGET aerograd_cli)
  aerograd_fuzzer(run_config LIBS aerograd_cli)
  # Regenerates corpus/ from the project's own writers (see write_corpus.cpp).
  add_executable(aerograd_fuzz_corpus write_corpus.cpp)
  target_link_libraries(aerograd_fuzz_corpus PRIVATE aerograd_cli)
endif()
if(EXISTS ${PROJECT_SOURCE_DIR}/nn/checkpoint.hpp)
  aerograd_fuzzer(checkpoint LIBS aerograd::nn)
endif()
