# Host daemon khepd and its modules (DESIGN.md 6). Dependencies point one
# way: io <- link <- log; mapping <- world, mapping <- localisation <- slam;
# planning <- control <- state, task; viz and app depend on everything and
# nothing depends on them.
foreach(dir io link log mapping world localisation slam planning control state task viz view app)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
