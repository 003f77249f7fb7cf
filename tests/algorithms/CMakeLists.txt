foreach(dir nn replay qwr theory alloc)
  add_subdirectory(${dir})
endforeach()
