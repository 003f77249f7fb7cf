# libwebp's demuxer and decoder read the files back (the writer links only the encoder)
pkg_check_modules(libwebpdemux REQUIRED IMPORTED_TARGET libwebpdemux)
qwr_test(render_tests SOURCES frame_test.cc mujoco_renderer_test.cc webp_writer_test.cc
                            report_videos_test.cc
         LIBS qwr_render qwr_envs_all qwr_db PkgConfig::libwebpdemux)
# report_videos_test.cc runs `qwr run` and `qwr report --videos`
add_dependencies(render_tests qwr)

# issue 28: qwr video, end to end
add_test(NAME "render: qwr video writes animated WebP files and names what is missing"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/video_cli.sh $<TARGET_FILE:qwr>)
set_tests_properties("render: qwr video writes animated WebP files and names what is missing"
                     PROPERTIES TIMEOUT 180 LABELS render)
