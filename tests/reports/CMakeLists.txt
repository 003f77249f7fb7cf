qwr_test(reports_tests SOURCES statistics_test.cc builder_test.cc LIBS qwr_reports)
