# tests/host: one folder per host module, each added when present, so every
# module's engineer adds their own folder without touching this file.
foreach(dir io link log app mapping world localisation slam planning control state task viz view)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
