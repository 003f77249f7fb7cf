# qwr_reports: statistics, curve resampling, SVG plots, reference values, the report builder and
# the database loader. The builder consumes a plain ReportData (report_data.h); only load.cc reads
# the database (read-only). Numbers the report shows but does not compute (the chains' uniform
# returns, Theorem 2) come in ReportData from the application: reports/ includes nothing from
# algorithms/ or envs/ (tests/reports/layer_check.sh fails if it does).
add_library(qwr_reports statistics.cc reference.cc svg.cc document.cc sections.cc builder.cc
                        scores_section.cc aggregates.cc load.cc configuration.cc paper_table.cc
                        paper_table_render.cc verdict.cc cells.cc degenerate_verdict.cc degenerate_render.cc
                        degenerate_section.cc videos.cc report_folder.cc)
target_include_directories(qwr_reports PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(qwr_reports PUBLIC qwr_core qwr_db fmt::fmt)
