# qwr_nn: networks; qwr_replay: the buffer and TD(lambda); qwr_algorithms: agents + registry
foreach(dir nn replay)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
