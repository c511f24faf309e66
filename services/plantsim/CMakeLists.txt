# plantsim: pure plant simulators (core/), the node that hosts them over the transport (node/) and
# the daemon (main/).
add_subdirectory(core)
add_subdirectory(node)
