foreach(dir nn replay qwr awr sac ppo theory alloc)
  add_subdirectory(${dir})
endforeach()
