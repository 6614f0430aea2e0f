# Tools: proto_lint, the fixture generator, khep-sim, khep-flash, khep-bench, khep-eval.
foreach(dir proto_lint mkfixture srec sim flash bench eval)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
