# qwr_reports: statistics, curve resampling, SVG plots, reference values and the report builder.
# Independent of the database: it consumes a plain ReportData (report_data.h).
add_library(qwr_reports statistics.cc reference.cc svg.cc builder.cc)
target_include_directories(qwr_reports PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(qwr_reports PUBLIC qwr_core fmt::fmt)
target_compile_definitions(qwr_reports PRIVATE
  QWR_REPORTS_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
