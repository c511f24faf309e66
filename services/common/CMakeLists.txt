# Shared libraries: pure signal math and controller classes, the transport, the daemons' mains.
add_subdirectory(signal)
add_subdirectory(control)
add_subdirectory(transport)
add_subdirectory(daemon)
