# the default configuration builds the same whatever else is installed: configured against
# stand-ins of the benchmark peers, nothing links them
add_test(NAME "build: the default configuration links no benchmark peer CMake could find"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/default_configuration.sh ${PROJECT_SOURCE_DIR}
                 ${CMAKE_COMMAND})
set_tests_properties("build: the default configuration links no benchmark peer CMake could find"
                     PROPERTIES TIMEOUT 300 LABELS build)
