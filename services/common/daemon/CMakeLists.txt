# sintonia_daemon: what the daemons' mains share (run(): flags, stop signals, exit codes; the
# heartbeat). Not pure.
add_library(sintonia_daemon STATIC src/daemon.cc src/run.cc src/systemd_notify.cc)
target_include_directories(sintonia_daemon PUBLIC include)
target_link_libraries(sintonia_daemon PUBLIC sintonia_transport_core sintonia_wall_clock sintonia_cli_args PRIVATE sintonia_log)
sintonia_strict(sintonia_daemon)
sintonia_gtest(daemon_test unit test/daemon_test.cc)
target_link_libraries(daemon_test PRIVATE sintonia_daemon)
target_compile_definitions(daemon_test PRIVATE SINTONIA_VERSION="${PROJECT_VERSION}")
target_include_directories(daemon_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)  # notify_socket.h
