# The tuner: the pure VRFT core (core/) and the offline command-line front end (cli/).
add_subdirectory(core)
add_subdirectory(cli)
add_subdirectory(verify)
add_subdirectory(job)
add_subdirectory(ops)
add_subdirectory(report)
add_subdirectory(daemon)
add_subdirectory(cli_tune)
