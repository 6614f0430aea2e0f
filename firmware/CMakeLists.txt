# Firmware: the portable core (every build) and one board per build.
foreach(dir core hal/fake hal/sim hal/khepera2)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
