# Shared libraries: pure signal math and controller classes, JSON, text helpers, the log, the
# key = value reader and the fleet file on it, the commands' argument parsing, the transport, the
# daemons' mains.
add_subdirectory(signal)
add_subdirectory(control)
add_subdirectory(json)
add_subdirectory(text)
add_subdirectory(gain_text)
add_subdirectory(log)
add_subdirectory(config)
add_subdirectory(fleet)
add_subdirectory(cli_args)
add_subdirectory(transport)
add_subdirectory(daemon)
