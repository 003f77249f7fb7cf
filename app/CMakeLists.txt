add_executable(qwr main.cc commands.cc commands_db.cc commands_sweep.cc commands_report.cc
                   commands_video.cc report_videos.cc video_clip.cc)
target_link_libraries(qwr PRIVATE qwr_harness qwr_db qwr_envs_all qwr_sweeps qwr_reports qwr_render
                                  CLI11::CLI11)
# one stable path for the binary, whatever the source layout: <build>/bin/qwr, beside
# <build>/share/qwr (cmake/Data.cmake); installed as <prefix>/bin/qwr
set_target_properties(qwr PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
install(TARGETS qwr RUNTIME DESTINATION bin)
# the command files compile as one: each would otherwise compile CLI11's header-only
# implementation at -O3 on its own (most of each file's compile time); they hold command
# wiring only, so nothing a run computes depends on it
set_target_properties(qwr PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
