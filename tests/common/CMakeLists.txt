# tests/common: the wire, fixed point and the shared odometry. Sub-folders are
# added when present.
foreach(dir codec fixed odom)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
