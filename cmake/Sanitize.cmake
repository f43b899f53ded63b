# AEROGRAD_SANITIZE=ON: AddressSanitizer + UndefinedBehaviorSanitizer on every
# target, and the libFuzzer targets of fuzz/. Clang only: libFuzzer and
# -fsanitize=fuzzer-no-link are clang's (docs/sanitizers.md).
#
# Include after aerograd_flags exists: the sanitizer runtime must also be
# linked into anything built against an installed sanitized package.
option(AEROGRAD_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer and the fuzz targets (clang)" OFF)

if(AEROGRAD_SANITIZE)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "AEROGRAD_SANITIZE=ON needs clang (libFuzzer is clang's), but the C++ compiler is "
                        "${CMAKE_CXX_COMPILER_ID} (${CMAKE_CXX_COMPILER}). Configure a fresh build directory with "
                        "-DCMAKE_CXX_COMPILER=clang++ (Debian packages clang and libclang-rt-14-dev).")
  endif()
  set(AEROGRAD_SANITIZER_FLAGS -fsanitize=address,undefined)
  # -fno-sanitize-recover=all: an undefined-behaviour report aborts the
  # process, so a test or fuzz run with one fails instead of printing and
  # passing. fuzzer-no-link instruments everything for libFuzzer's coverage;
  # only the fuzz targets link the fuzzer itself (-fsanitize=fuzzer).
  add_compile_options(${AEROGRAD_SANITIZER_FLAGS} -fno-sanitize-recover=all -fno-omit-frame-pointer
                      -fsanitize=fuzzer-no-link)
  add_link_options(${AEROGRAD_SANITIZER_FLAGS})
  # Installed sanitized libraries reference the sanitizer runtime: consumers
  # of the package must link it too.
  target_compile_options(aerograd_flags INTERFACE ${AEROGRAD_SANITIZER_FLAGS})
  target_link_options(aerograd_flags INTERFACE ${AEROGRAD_SANITIZER_FLAGS})
endif()
