# plantsim: pure plant simulators (core/); the DDS daemon that hosts them comes later.
add_subdirectory(core)
add_subdirectory(node)
