# The size and repetition limits of the project's own code (structure_check.sh): functions of at
# most 100 lines, files of at most 500, no repeated block of 10 lines. jscpd is what
# scripts/setup.sh installs from the npm registry; without it the test fails and says so.
find_program(QWR_JSCPD jscpd HINTS "$ENV{QWR_TOOLS_DIR}/node_modules/.bin"
                                   /usr/local/lib/qwr-tools/node_modules/.bin)
add_test(NAME structure_check
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/structure_check.sh ${PROJECT_SOURCE_DIR}
                 ${QWR_JSCPD})
set_tests_properties(structure_check PROPERTIES LABELS structure)
