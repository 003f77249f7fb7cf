qwr_test(sweeps_tests SANITIZER SOURCES spec_test.cc plan_test.cc filter_test.cc runner_test.cc slurm_test.cc
         LIBS qwr_sweeps)

# end to end with the real binary: plan errors, dry run, a SIGKILLed sweep resumed to completion,
# a failing cell reported while the rest complete
add_test(NAME "sweeps: a killed local sweep resumes to every cell done exactly once"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/local_sweep.sh $<TARGET_FILE:qwr>)
set_tests_properties("sweeps: a killed local sweep resumes to every cell done exactly once"
                     PROPERTIES TIMEOUT 240 LABELS sweeps)

# the real Slurm integration test: a single-node cluster on localhost (munged, slurmctld,
# slurmd) runs the job array `qwr sweep --slurm` writes, and its merge job
add_test(NAME "sweeps: a job array on a real single-node Slurm cluster merges every cell"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_integration.sh $<TARGET_FILE:qwr>)
set_tests_properties("sweeps: a job array on a real single-node Slurm cluster merges every cell"
                     PROPERTIES TIMEOUT 300 LABELS slurm RUN_SERIAL TRUE)

# issue 13: a sweep SIGKILLed at random moments, then rerun, has every table equal to an
# uninterrupted sweep's (time, host, pid and provenance columns excepted)
add_test(NAME "sweeps: a sweep killed at random moments ends with the tables of an uninterrupted one"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/killed_sweep_tables.sh $<TARGET_FILE:qwr>)
set_tests_properties(
  "sweeps: a sweep killed at random moments ends with the tables of an uninterrupted one"
  PROPERTIES TIMEOUT 240 LABELS sweeps)

# issue 21: scripts/campaign.sh (start, a second start, stop, resume, status, merge into shards)
# and `qwr sweep --deadline` on a toy sweep, the deadline's clock driven by the test
add_test(NAME "sweeps: the campaign runs, stops, resumes and merges; a deadline stops a cell at an iteration boundary"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/campaign_test.sh $<TARGET_FILE:qwr> ${PROJECT_SOURCE_DIR})
set_tests_properties(
  "sweeps: the campaign runs, stops, resumes and merges; a deadline stops a cell at an iteration boundary"
  PROPERTIES TIMEOUT 300 LABELS sweeps)

# issue 21: the run ids of every cell of every sweep file are pinned (tests/sweeps/run_ids.txt)
add_test(NAME "sweeps: the run ids of every cell of every sweep in sweeps/ are the pinned ones"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_ids_check.sh $<TARGET_FILE:qwr> ${PROJECT_SOURCE_DIR})
set_tests_properties("sweeps: the run ids of every cell of every sweep in sweeps/ are the pinned ones"
                     PROPERTIES TIMEOUT 120 LABELS sweeps)

# issue 22: an entry without a preset runs the algorithm's declared defaults, end to end
add_test(NAME "sweeps: an entry without a preset runs the algorithm's declared defaults"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/default_preset.sh $<TARGET_FILE:qwr>)
set_tests_properties("sweeps: an entry without a preset runs the algorithm's declared defaults"
                     PROPERTIES TIMEOUT 120 LABELS sweeps)

# issue 21 items 3 and 4: a sweep adopts a hand run; a run whose results_version the test rewrites
# is stale everywhere, and --rerun-stale archives and retrains it
add_test(NAME "sweeps: a sweep adopts a hand run; a stale run is reported, refused, archived and retrained"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/adopt_stale.sh $<TARGET_FILE:qwr> ${PROJECT_SOURCE_DIR})
set_tests_properties("sweeps: a sweep adopts a hand run; a stale run is reported, refused, archived and retrained"
                     PROPERTIES TIMEOUT 120 LABELS sweeps)
