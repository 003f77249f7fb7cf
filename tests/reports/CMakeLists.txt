qwr_test(reports_tests SANITIZER SOURCES statistics_test.cc builder_test.cc load_test.cc verdict_test.cc
                       paper_table_test.cc figures_test.cc svg_test.cc
                       degenerate_section_test.cc videos_test.cc report_folder_test.cc
         LIBS qwr_reports qwr_db qwr_envs_toy)
# load_test.cc runs `qwr report`
add_dependencies(reports_tests qwr)

# the layer rule of docs/architecture.md: reports/ includes nothing from algorithms/, envs/,
# harness/ or render/
add_test(NAME "reports: no file of reports/ includes algorithms/, envs/, harness/ or render/"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layer_check.sh ${PROJECT_SOURCE_DIR}/reports)
set_tests_properties("reports: no file of reports/ includes algorithms/, envs/, harness/ or render/"
                     PROPERTIES TIMEOUT 60 LABELS layers)
