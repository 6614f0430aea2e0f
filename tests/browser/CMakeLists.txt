# The web view (host/view) against real processes: khepd run --sim --fast
# --view and khepd view, Debian's chromium headless driven over its DevTools
# protocol, raw sockets for a slow reader and oversized requests (label
# browser). view_test.py CASE runs one case; each takes under ~15 s.
if(TARGET khepd AND TARGET khep-sim)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  foreach(case page replay refuse limits slow-reader)
    add_test(NAME browser_${case}
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/view_test.py
                     $<TARGET_FILE:khepd> ${case})
    # khepd finds khep-sim beside its build (KHEP_SIM names it for sure).
    set_tests_properties(browser_${case} PROPERTIES LABELS browser TIMEOUT 120
                         ENVIRONMENT "KHEP_SIM=$<TARGET_FILE:khep-sim>")
  endforeach()
  # Chromium takes both cores in bursts while it starts and draws; beside
  # it the real-time pty tests saw their peers late (integration_restart
  # failed once so), so the cases that start it run alone (about 30 s).
  set_tests_properties(browser_page browser_replay browser_slow-reader PROPERTIES RUN_SERIAL TRUE)
  # AddressSanitizer keeps freed memory in quarantine: no RSS bound there.
  if(KHEP_SANITIZE)
    set_property(TEST browser_slow-reader APPEND PROPERTY ENVIRONMENT KHEP_SANITIZED=1)
  endif()
  # Chromium and whole missions under ASan + UBSan: too slow beside the others.
  khep_slow_when_sanitized(browser_page browser_replay browser_slow-reader)
endif()
