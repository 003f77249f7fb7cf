# The data the binary reads at run time (core/data.h): the MuJoCo models and the published
# reference results. The build stages them in <build>/share/qwr beside <build>/bin/qwr, so that
# the build tree is laid out as an install is, and `cmake --install` puts them in
# <prefix>/share/qwr beside <prefix>/bin/qwr. No path of the source tree is compiled in.
set(QWR_DATA_DIR_NAME share/qwr)
file(GLOB _qwr_models CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/envs/mujoco/models/*.xml)
set(_qwr_references ${PROJECT_SOURCE_DIR}/reports/reference-results.csv
                    ${PROJECT_SOURCE_DIR}/reports/reference-checks.csv)
set(_qwr_staged)
foreach(_src IN LISTS _qwr_models _qwr_references)
  get_filename_component(_name ${_src} NAME)
  if(_src IN_LIST _qwr_models)
    set(_dst ${PROJECT_BINARY_DIR}/${QWR_DATA_DIR_NAME}/models/${_name})
  else()
    set(_dst ${PROJECT_BINARY_DIR}/${QWR_DATA_DIR_NAME}/${_name})
  endif()
  add_custom_command(OUTPUT ${_dst} COMMAND ${CMAKE_COMMAND} -E copy_if_different ${_src} ${_dst}
                     DEPENDS ${_src} COMMENT "Staging ${_name} in ${QWR_DATA_DIR_NAME}")
  list(APPEND _qwr_staged ${_dst})
endforeach()
add_custom_target(qwr_data ALL DEPENDS ${_qwr_staged})
# everything that links the core may read the data
add_dependencies(qwr_core qwr_data)

install(FILES ${_qwr_models} DESTINATION ${QWR_DATA_DIR_NAME}/models)
install(FILES ${_qwr_references} DESTINATION ${QWR_DATA_DIR_NAME})
