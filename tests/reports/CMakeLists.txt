qwr_test(reports_tests SANITIZER SOURCES statistics_test.cc builder_test.cc load_test.cc verdict_test.cc
                       paper_table_test.cc figures_test.cc
                       degenerate_section_test.cc
         LIBS qwr_reports qwr_db)
# load_test.cc runs `qwr report`
add_dependencies(reports_tests qwr)
