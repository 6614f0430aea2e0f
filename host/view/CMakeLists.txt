# The web view's server (view_server.hpp): cpp-httplib, the page under page/
# compiled in as byte arrays. It uses nothing of khep; khepd (app/) gives it
# frames and takes its controls.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(Threads REQUIRED)

set(KHEP_VIEW_PAGE
  ${CMAKE_CURRENT_SOURCE_DIR}/page/index.html
  ${CMAKE_CURRENT_SOURCE_DIR}/page/view.js
  ${CMAKE_CURRENT_SOURCE_DIR}/page/view.css)
set(KHEP_VIEW_PAGE_CPP ${CMAKE_CURRENT_BINARY_DIR}/page_files.cpp)
add_custom_command(
  OUTPUT ${KHEP_VIEW_PAGE_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUT=${KHEP_VIEW_PAGE_CPP} -DNAMESPACE=khep::view
          -DHEADER=${CMAKE_CURRENT_SOURCE_DIR}/page_files.hpp "-DFILES=${KHEP_VIEW_PAGE}"
          -P ${PROJECT_SOURCE_DIR}/tools/cmake/embed_files.cmake
  DEPENDS ${KHEP_VIEW_PAGE} ${PROJECT_SOURCE_DIR}/tools/cmake/embed_files.cmake
  COMMENT "Embedding the view page"
  VERBATIM)

add_library(khep_view STATIC view_server.cpp ${KHEP_VIEW_PAGE_CPP})
add_library(khep::view ALIAS khep_view)
target_include_directories(khep_view PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(khep_view PUBLIC cxx_std_17)
target_link_libraries(khep_view PRIVATE PkgConfig::CPP_HTTPLIB Threads::Threads khep::warnings)
