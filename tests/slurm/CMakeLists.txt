# Sharded benchmark matrix and Slurm (issue 12). Both tests are shell scripts run with bash.
#   slurm_merge    bench --shard + merge, no Slurm needed
#   slurm_cluster  a real one-node Slurm (munged, slurmctld, slurmd started by the test, as
#                  root); fails without Slurm when CI=true, skipped (77) otherwise. Label
#                  "slurm"; RUN_SERIAL because its node offers the machine's 2 CPUs to the jobs.
add_test(NAME slurm_merge
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_merge.sh $<TARGET_FILE:accelbench>
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(slurm_merge PROPERTIES LABELS unit TIMEOUT 300)
add_test(NAME slurm_cluster
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_slurm.sh $<TARGET_FILE:accelbench>
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(slurm_cluster PROPERTIES LABELS slurm TIMEOUT 400 SKIP_RETURN_CODE 77
                     RUN_SERIAL TRUE)
