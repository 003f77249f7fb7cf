qwr_test(sweeps_tests SOURCES spec_test.cc plan_test.cc runner_test.cc slurm_test.cc
         LIBS qwr_sweeps)

# the real Slurm integration test: a single-node cluster on localhost (munged, slurmctld,
# slurmd) runs a generated job array and its merge job
add_executable(sweeps_slurm_fixture slurm_fixture.cc)
target_link_libraries(sweeps_slurm_fixture PRIVATE qwr_sweeps)
add_test(NAME "sweeps: a job array on a real single-node Slurm cluster merges every cell"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_integration.sh
                 $<TARGET_FILE:sweeps_slurm_fixture> ${CMAKE_CURRENT_SOURCE_DIR}/data/slurm_sweep.toml)
set_tests_properties("sweeps: a job array on a real single-node Slurm cluster merges every cell"
                     PROPERTIES TIMEOUT 300 LABELS slurm RUN_SERIAL TRUE)
