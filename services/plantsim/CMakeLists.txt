# plantsim: pure plant simulators (core/), the node that hosts them over the transport (node/) and
# the daemon (daemon/).
add_subdirectory(core)
add_subdirectory(node)
if(SINTONIA_WITH_DDS)
  add_subdirectory(daemon)
endif()
