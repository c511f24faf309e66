# The plantsim node: transport interface only (works over the in-process bus too).
add_library(sintonia_plantsim_node STATIC src/plant_node.cc)
target_include_directories(sintonia_plantsim_node PUBLIC include)
target_link_libraries(sintonia_plantsim_node PUBLIC sintonia_plantsim_core sintonia_fleet sintonia_transport_core
  PRIVATE sintonia_wall_clock)
sintonia_strict(sintonia_plantsim_node)
