# Finds libxsmm (Debian: libxsmm-dev, static libraries) and defines the
# imported target Libxsmm::xsmm when it is there. Included by the project and
# by the installed package's config, so that users of a package built with
# the xsmm backend link it too.
#
# libxsmm falls back to BLAS for products its JIT cannot generate; aerograd
# never asks it to (it runs Eigen then), so libxsmmnoblas stands in for BLAS.
find_path(LIBXSMM_INCLUDE_DIR libxsmm.h)
find_library(LIBXSMM_LIBRARY NAMES xsmm)
find_library(LIBXSMM_NOBLAS_LIBRARY NAMES xsmmnoblas)
if(LIBXSMM_INCLUDE_DIR AND LIBXSMM_LIBRARY AND LIBXSMM_NOBLAS_LIBRARY AND NOT TARGET Libxsmm::xsmm)
  find_package(Threads REQUIRED)
  add_library(Libxsmm::xsmm INTERFACE IMPORTED)
  # Static archives: libxsmm before the BLAS stand-in that resolves its calls.
  set_target_properties(Libxsmm::xsmm PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${LIBXSMM_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES "${LIBXSMM_LIBRARY};${LIBXSMM_NOBLAS_LIBRARY};Threads::Threads;${CMAKE_DL_LIBS};m;rt")
endif()
