# host/log: .klog format, torn tails, replay, info and export.
khep_add_test(test_klog SOURCES test_klog.cpp
  LIBS khep::log khep::cmocka LABELS host)
khep_add_test(test_klog_full SOURCES test_klog_full.cpp
  LIBS khep::log khep::cmocka LABELS host)
