# The controller node (fleet-file sections, the thin DDS shell over LoopHost) and the daemon.
add_library(sintonia_controller_node STATIC src/controller_config.cc src/controller_node.cc)
target_include_directories(sintonia_controller_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sintonia_controller_node PUBLIC sintonia_controller_host sintonia_fleet_config
  sintonia_transport_core PRIVATE sintonia_wall_clock sintonia_log)
sintonia_strict(sintonia_controller_node)

if(SINTONIA_WITH_DDS)
  add_executable(sintonia-controller ${CMAKE_CURRENT_SOURCE_DIR}/../main/controller_main.cc)
  target_link_libraries(sintonia-controller PRIVATE sintonia_controller_node sintonia_transport sintonia_daemon sintonia_log)
  sintonia_strict(sintonia-controller)
  install(TARGETS sintonia-controller RUNTIME DESTINATION bin)
endif()
