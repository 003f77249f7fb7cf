add_library(qwr_core clock.cc count.cc data.cc hash.cc interrupt.cc json.cc params.cc process.cc
                     label.cc provenance.cc rng.cc serialize.cc spaces.cc strings.cc)
target_include_directories(qwr_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(qwr_core PUBLIC qwr_flags fmt::fmt)
set_source_files_properties(provenance.cc PROPERTIES COMPILE_DEFINITIONS
  "QWR_GIT_REV=\"${QWR_GIT_REV}\";QWR_BUILD_FLAGS=\"${QWR_BUILD_FLAGS}\";QWR_MUJOCO_VERSION=\"${QWR_MUJOCO_VERSION}\";QWR_VERSION=\"${PROJECT_VERSION}\"")
