# khep::srec: Motorola S-records (parse a line or a character stream, write,
# the memory image, the whole-file validator). Used by khep-flash and by the
# simulator's S-loader. No I/O beyond reading one file, no khep dependency.
add_library(khep_srec STATIC
  src/srec.cpp
  src/image.cpp
  src/validate.cpp)
add_library(khep::srec ALIAS khep_srec)
target_include_directories(khep_srec PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(khep_srec PUBLIC cxx_std_17)
target_link_libraries(khep_srec PRIVATE khep::warnings)
