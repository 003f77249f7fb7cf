# the committed Table 1 results: integrity, out of WAL, cells done in a dry run, report regenerates
add_test(NAME "results: table1.sqlite is consistent, its cells are done and its report regenerates"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/table1_check.sh $<TARGET_FILE:qwr>
                 ${PROJECT_SOURCE_DIR})
