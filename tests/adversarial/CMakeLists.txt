# Adversarial cases of the reliability issues, end to end with the real binary: each script
# reproduces what once went wrong and checks that it no longer does.

# issue 26, item 6: a sweep's report lists every cell the sweep counts done; a report replaces
# its folder whole (also when killed); a -wal file in a read-only folder is refused, not ignored
add_test(NAME "adversarial: reports list a sweep's done cells, replace their folder whole and never read a database without its log"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/reports.sh $<TARGET_FILE:qwr>)
set_tests_properties("adversarial: reports list a sweep's done cells, replace their folder whole and never read a database without its log"
                     PROPERTIES TIMEOUT 180 LABELS adversarial)
