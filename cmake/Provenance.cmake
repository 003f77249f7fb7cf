# Build facts baked into the binary for run provenance: code version, compiler, flags.
find_package(Git QUIET)
set(QWR_GIT_REV "unknown")
if(GIT_FOUND AND EXISTS "${PROJECT_SOURCE_DIR}/.git")
  execute_process(COMMAND "${GIT_EXECUTABLE}" describe --always --dirty --abbrev=12
                  WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}" OUTPUT_VARIABLE QWR_GIT_REV
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(NOT QWR_GIT_REV)
    set(QWR_GIT_REV "unknown")
  endif()
endif()
string(TOUPPER "${CMAKE_BUILD_TYPE}" _qwr_bt)
set(QWR_BUILD_FLAGS "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_qwr_bt}} ${QWR_ISA_FLAGS}")
string(STRIP "${QWR_BUILD_FLAGS}" QWR_BUILD_FLAGS)
