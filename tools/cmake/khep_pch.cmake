# One precompiled header for the C++ of the host and sanitize presets: the
# standard headers most host and test files include, parsed once per build
# instead of once per file (about 400 C++ files, most of them small, so the
# headers cost more compiler time than the code). Every C++ library and
# program of the build reuses the one PCH of khep_pch, which is built with
# the same flags (khep::warnings brings the sanitizer flags in the sanitize
# preset). Files still include what they use: the PCH only makes those
# includes cheap, and a build with KHEP_PCH OFF (as with a compiler
# launcher) checks that nothing relies on it.
#
# Not for C (firmware/, common/), the m68k presets or the clang fuzz build,
# which is a project of its own. ccache caches a PCH build only with
# sloppiness pch_defines,time_macros, so with a compiler launcher set the
# default is OFF: the cache then saves more than the PCH would.
if(CMAKE_CXX_COMPILER_LAUNCHER)
  set(khep_pch_default OFF)
else()
  set(khep_pch_default ON)
endif()
option(KHEP_PCH "Precompile the common standard C++ headers (host and sanitize presets)"
       ${khep_pch_default})

# The standard headers that more than a few dozen host files include. A
# heavier set (iostream, regex, CLI11) makes every file load a bigger PCH for
# headers few of them use.
set(KHEP_PCH_HEADERS
  <algorithm> <array> <cerrno> <cmath> <cstddef> <cstdint> <cstdio> <cstdlib> <cstring>
  <deque> <fstream> <functional> <memory> <optional> <sstream> <stdexcept> <string>
  <utility> <vector>)

# khep_pch_reuse_all(): every C++ library and program defined so far under
# this directory reuses khep_pch's header. Called once, at the end of the top
# CMakeLists.txt, so that no module's CMakeLists.txt has to name it.
function(khep_pch_reuse_all)
  if(NOT KHEP_PCH OR NOT KHEP_TARGET STREQUAL "host")
    return()
  endif()
  file(WRITE ${CMAKE_BINARY_DIR}/khep_pch/khep_pch.cpp
       "// The translation unit that builds the precompiled header (tools/cmake/khep_pch.cmake).\n")
  add_library(khep_pch STATIC ${CMAKE_BINARY_DIR}/khep_pch/khep_pch.cpp)
  target_link_libraries(khep_pch PRIVATE khep::warnings)
  target_precompile_headers(khep_pch PRIVATE ${KHEP_PCH_HEADERS})
  _khep_pch_targets(${CMAKE_SOURCE_DIR} targets)
  foreach(t ${targets})
    get_target_property(type ${t} TYPE)
    if(NOT type MATCHES "^(STATIC_LIBRARY|OBJECT_LIBRARY|EXECUTABLE)$" OR t STREQUAL khep_pch)
      continue()
    endif()
    get_target_property(sources ${t} SOURCES)
    set(cxx ${sources})
    list(FILTER cxx INCLUDE REGEX "\\.(cpp|cc|cxx)$")
    get_target_property(own ${t} PRECOMPILE_HEADERS)
    if(NOT cxx OR own)
      continue()
    endif()
    target_precompile_headers(${t} REUSE_FROM khep_pch)
    # The C files of a mixed target (a C fuzz target with its C++ main) keep
    # no PCH: khep_pch has none for C.
    set(c ${sources})
    list(FILTER c INCLUDE REGEX "\\.c$")
    get_target_property(dir ${t} SOURCE_DIR)
    foreach(f ${c})
      if(NOT IS_ABSOLUTE ${f})
        set(f ${dir}/${f})
      endif()
      set_source_files_properties(${f} TARGET_DIRECTORY ${t} PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
    endforeach()
  endforeach()
endfunction()

function(_khep_pch_targets dir out)
  get_property(found DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(sub ${subdirs})
    _khep_pch_targets(${sub} more)
    list(APPEND found ${more})
  endforeach()
  set(${out} ${found} PARENT_SCOPE)
endfunction()
