# The tuner node: a thin DDS shell around the job engine (services/tuner/job).
add_library(sintonia_tuner_node STATIC src/tuner_node.cc)
target_include_directories(sintonia_tuner_node PUBLIC include)
target_link_libraries(sintonia_tuner_node PUBLIC sintonia_tuner_job sintonia_tuner_journal sintonia_transport sintonia_recorder_node
                      PRIVATE sintonia_controller_config sintonia_tuner_report sintonia_text sintonia_wall_clock
                              sintonia_log)
sintonia_strict(sintonia_tuner_node)
