# tests/common: the wire and fixed point. Sub-folders are added when present.
foreach(dir codec fixed)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
