# the default configuration builds the same whatever else is installed: configured against
# stand-ins of the benchmark peers, nothing links them
add_test(NAME "build: the default configuration links no benchmark peer CMake could find"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/default_configuration.sh ${PROJECT_SOURCE_DIR}
                 ${CMAKE_COMMAND})
set_tests_properties("build: the default configuration links no benchmark peer CMake could find"
                     PROPERTIES TIMEOUT 300 LABELS build)

# issue 24: cmake --install puts bin/qwr and share/qwr under a prefix; the installed binary
# finds its data relative to itself or through QWR_DATA_DIR, never through a source path
add_test(NAME "build: the installed qwr finds its data beside itself or in QWR_DATA_DIR"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} ${CMAKE_COMMAND})
set_tests_properties("build: the installed qwr finds its data beside itself or in QWR_DATA_DIR"
                     PROPERTIES TIMEOUT 120 LABELS build)
