// The page's files, compiled in by tools/cmake/embed_files.cmake from
// host/view/page/ (the build writes page_files.cpp).
#ifndef KHEP_HOST_VIEW_PAGE_FILES_HPP_
#define KHEP_HOST_VIEW_PAGE_FILES_HPP_

#include <cstddef>

namespace khep::view {

struct EmbeddedFile {
  const char* name;           // the file's base name ("index.html")
  const unsigned char* data;  // its bytes, then a 0 not counted in size
  size_t size;                // bytes
};

extern const EmbeddedFile kEmbeddedFiles[];
extern const size_t kEmbeddedFileCount;

}  // namespace khep::view

#endif  // KHEP_HOST_VIEW_PAGE_FILES_HPP_
