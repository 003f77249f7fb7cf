foreach(dir nn replay qwr awr theory alloc)
  add_subdirectory(${dir})
endforeach()
