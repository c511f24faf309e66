# Shared libraries: pure signal math and controller classes, and the transport.
add_subdirectory(signal)
add_subdirectory(control)
add_subdirectory(transport)
