# Shared libraries: pure signal math and controller classes, text helpers, the log, the transport, the
# daemons' mains.
add_subdirectory(signal)
add_subdirectory(control)
add_subdirectory(json)
add_subdirectory(text)
add_subdirectory(log)
add_subdirectory(transport)
add_subdirectory(daemon)
