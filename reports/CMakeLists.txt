# qwr_reports: statistics, curve resampling, SVG plots, reference values, the report builder and
# the database loader. The builder consumes a plain ReportData (report_data.h); only load.cc reads
# the database (read-only).
add_library(qwr_reports statistics.cc reference.cc svg.cc builder.cc load.cc configuration.cc
                        paper_table.cc verdict.cc cells.cc
                        degenerate_section.cc theorem2.cc)
target_include_directories(qwr_reports PUBLIC ${PROJECT_SOURCE_DIR})
# degenerate_section.cc reads the chains' exact returns; theorem2.cc runs QWR's actor update
target_link_libraries(qwr_reports PUBLIC qwr_core qwr_db qwr_algorithms qwr_envs_toy fmt::fmt)
