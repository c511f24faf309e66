# The fleet file reader (shared by both daemons) and the plantsim node + daemon.
add_library(sintonia_fleet_config STATIC src/fleet_file.cc)
target_include_directories(sintonia_fleet_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sintonia_fleet_config PRIVATE sintonia_text)
sintonia_strict(sintonia_fleet_config)

# The node: transport interface only (works over the in-process bus too).
add_library(sintonia_plantsim_node STATIC src/plant_node.cc)
target_include_directories(sintonia_plantsim_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sintonia_plantsim_node PUBLIC sintonia_plantsim_core sintonia_fleet_config sintonia_transport_core)
sintonia_strict(sintonia_plantsim_node)

if(SINTONIA_WITH_DDS)
  add_executable(sintonia-plantsim ${CMAKE_CURRENT_SOURCE_DIR}/../main/plantsim_main.cc)
  target_link_libraries(sintonia-plantsim PRIVATE sintonia_plantsim_node sintonia_transport sintonia_daemon sintonia_log)
  sintonia_strict(sintonia-plantsim)
  install(TARGETS sintonia-plantsim RUNTIME DESTINATION bin)
endif()

sintonia_gtest(fleet_file_test unit test/fleet_file_test.cc)
target_link_libraries(fleet_file_test PRIVATE sintonia_plantsim_node sintonia_controller_node)
target_compile_definitions(fleet_file_test PRIVATE SINTONIA_FLEET_CONF="${PROJECT_SOURCE_DIR}/deploy/fleet/fleet.conf")
