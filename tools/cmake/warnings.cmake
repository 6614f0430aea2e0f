# khep::warnings: the project's warning set, as an INTERFACE target so that no global flag
# variable is touched. -Werror only when KHEP_WERROR is on (CI).
add_library(khep_warnings INTERFACE)
add_library(khep::warnings ALIAS khep_warnings)
target_compile_options(khep_warnings INTERFACE
  -Wall -Wextra -Wshadow -Wpointer-arith -Wcast-align -Wundef
  $<$<COMPILE_LANGUAGE:C>:-Wstrict-prototypes -Wmissing-prototypes>
  $<$<BOOL:${KHEP_WERROR}>:-Werror>)

# khep::sanitize: ASan + UBSan for the sanitize preset; empty otherwise.
add_library(khep_sanitize INTERFACE)
add_library(khep::sanitize ALIAS khep_sanitize)
if(KHEP_SANITIZE)
  target_compile_options(khep_sanitize INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(khep_sanitize INTERFACE -fsanitize=address,undefined)
  target_link_libraries(khep_warnings INTERFACE khep_sanitize)
endif()

# khep_cli11_sources(FILE...): these files of the current folder include CLI11,
# which Debian ships header only (2.1.2, no precompiled mode): including it
# costs 7 s of compiler time at -O2 and 4 s at -O0 before any option is
# declared, 13.6 s and 7.8 s for khepd_main.cpp. The code runs once per
# program start, so it is built at -O0 in every preset (the last -O given
# wins); the sanitize preset keeps its instrumentation. They do not use the
# precompiled header (khep_pch.cmake): GCC refuses one built at another -O.
function(khep_cli11_sources)
  set_property(SOURCE ${ARGN} APPEND PROPERTY COMPILE_OPTIONS -O0)
  set_property(SOURCE ${ARGN} PROPERTY SKIP_PRECOMPILE_HEADERS ON)
endfunction()
