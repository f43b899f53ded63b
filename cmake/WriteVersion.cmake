# Run at build time (cmake -P): writes OUT with the current git commit, with
# "-dirty" when tracked files differ from it, so every binary states exactly
# which code it was built from. The file is only touched when it changes.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY "${SRC}"
  OUTPUT_VARIABLE commit OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR NOT commit)
  set(commit "unknown")
else()
  execute_process(COMMAND git status --porcelain --untracked-files=no WORKING_DIRECTORY "${SRC}"
    OUTPUT_VARIABLE changes OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(changes)
    string(APPEND commit "-dirty")
  endif()
endif()
file(WRITE "${OUT}.tmp" "#pragma once\n#define AEROGRAD_VERSION \"${VERSION}\"\n#define AEROGRAD_GIT_COMMIT \"${commit}\"\n"
  "#define AEROGRAD_ARCH \"${ARCH}\"\n#define AEROGRAD_COMPILER \"${COMPILER}\"\n")
execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different "${OUT}.tmp" "${OUT}")
file(REMOVE "${OUT}.tmp")
