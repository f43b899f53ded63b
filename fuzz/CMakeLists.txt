# libFuzzer targets, built only with AEROGRAD_SANITIZE=ON (cmake/Sanitize.cmake),
# so they run under ASan + UBSan. Each also registers a bounded run with CTest
# (label "fuzz"): the committed seeds of corpus/<name>/ plus what the fuzzer
# finds in its share of AEROGRAD_FUZZ_SECONDS; any crash, leak, sanitizer
# report or uncaught exception fails it and leaves the input in the build tree
# (fuzz/artifacts/<name>/). docs/sanitizers.md says how to run one by hand.
set(AEROGRAD_FUZZ_SECONDS 240 CACHE STRING
    "Seconds of fuzzing as CTest tests, shared out evenly over the fuzz targets (at least 10 each)")

# aerograd_fuzzer(NAME LIBS ...): fuzz_NAME.cpp -> fuzz_NAME; its test is added below.
set(aerograd_fuzzers "")
function(aerograd_fuzzer name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARG_LIBS})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set(aerograd_fuzzers ${aerograd_fuzzers} ${name} PARENT_SCOPE)
endfunction()

aerograd_fuzzer(safetensors LIBS aerograd::nn)
aerograd_fuzzer(scenario LIBS aerograd::env nlohmann_json::nlohmann_json)
if(TARGET aerograd_cli)
  aerograd_fuzzer(run_config LIBS aerograd_cli)
  aerograd_fuzzer(run_spec LIBS aerograd_cli)
  aerograd_fuzzer(set_override LIBS aerograd_cli)
  # Regenerates corpus/ from the project's own writers (see write_corpus.cpp).
  add_executable(aerograd_fuzz_corpus write_corpus.cpp)
  target_link_libraries(aerograd_fuzz_corpus PRIVATE aerograd_cli)
endif()
if(EXISTS ${PROJECT_SOURCE_DIR}/nn/checkpoint.hpp)
  aerograd_fuzzer(checkpoint LIBS aerograd::nn)
endif()

# One test fuzz.NAME per target, each running its share of the budget: a new
# target makes every share smaller, not the fuzzing longer.
list(LENGTH aerograd_fuzzers fuzz_count)
math(EXPR fuzz_share "${AEROGRAD_FUZZ_SECONDS} / ${fuzz_count}")
if(fuzz_share LESS 10)
  set(fuzz_share 10)
endif()
# The time limit is the fuzzer's own; the test's timeout only catches a hung run.
math(EXPR fuzz_timeout "${fuzz_share} + 120")
foreach(name IN LISTS aerograd_fuzzers)
  add_test(NAME fuzz.${name}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:fuzz_${name}>
            ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${CMAKE_CURRENT_BINARY_DIR} ${fuzz_share})
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT ${fuzz_timeout})
endforeach()
