# qwr_envs: the interface; one library per suite; qwr_envs_all: the registry over all of them
add_library(qwr_envs env.cc)
target_include_directories(qwr_envs PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(qwr_envs PUBLIC qwr_core)

foreach(dir mujoco minatar toy)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/registry.cc)
  add_library(qwr_envs_all registry.cc)
  target_link_libraries(qwr_envs_all PUBLIC qwr_envs qwr_envs_mujoco qwr_envs_minatar qwr_envs_toy)
endif()
