# The tuner: the pure VRFT core (core/), data gate and verification (verify/), the job engine
# (job/), reports (report/), fleet campaigns over its jobs (campaign/), the node and daemon, and the
# commands (cli/).
add_subdirectory(core)
add_subdirectory(cli)
add_subdirectory(campaign)
add_subdirectory(verify)
add_subdirectory(job)
add_subdirectory(report)
if(SINTONIA_WITH_DDS)
  add_subdirectory(node)
  add_subdirectory(daemon)
endif()
