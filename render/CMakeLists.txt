# qwr_render: the frames of `qwr video` (MuJoCo's offscreen renderer, MinAtar grids, text) and
# the animated WebP files they go into. Linked by app/ only.
pkg_check_modules(libwebp IMPORTED_TARGET libwebp libwebpmux)
find_path(QWR_OSMESA_INCLUDE GL/osmesa.h)
if(NOT libwebp_FOUND OR NOT QWR_OSMESA_INCLUDE)
  message(FATAL_ERROR "qwr_render needs libwebp (with its mux library) and the OSMesa header: "
                      "run scripts/setup.sh (it installs libwebp-dev and libosmesa6-dev)")
endif()
add_library(qwr_render frame.cc minatar_renderer.cc mujoco_renderer.cc webp_writer.cc)
target_include_directories(qwr_render PUBLIC ${PROJECT_SOURCE_DIR} PRIVATE ${QWR_OSMESA_INCLUDE})
# libOSMesa itself is loaded at run time (render/mujoco_renderer.h), so that a machine without
# it gets an error naming it rather than a binary that does not start
target_link_libraries(qwr_render PUBLIC qwr_core mujoco::mujoco PRIVATE PkgConfig::libwebp
                                                                        ${CMAKE_DL_LIBS})
