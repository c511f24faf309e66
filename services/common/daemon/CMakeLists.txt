# sintonia_daemon: what the daemons' mains share (stop signals, flags, heartbeat). Not pure.
add_library(sintonia_daemon STATIC src/daemon.cc)
target_include_directories(sintonia_daemon PUBLIC include)
target_link_libraries(sintonia_daemon PUBLIC sintonia_transport_core sintonia_wall_clock)
sintonia_strict(sintonia_daemon)
sintonia_gtest(daemon_test unit test/daemon_test.cc)
target_link_libraries(daemon_test PRIVATE sintonia_daemon)
