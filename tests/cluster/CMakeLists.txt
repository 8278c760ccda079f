# The cluster path (label cluster, in ./dqp test --full): a single-node Slurm
# on this machine runs the README's job-array campaign (./dqp bench --slurm);
# its merged runs must equal the same campaign in one process.
add_test(NAME cluster.slurm_job_array_equals_one_process
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_campaign.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}
          ${CMAKE_BINARY_DIR}/cluster)
set_tests_properties(cluster.slurm_job_array_equals_one_process PROPERTIES LABELS cluster RUN_SERIAL TRUE TIMEOUT 900)
