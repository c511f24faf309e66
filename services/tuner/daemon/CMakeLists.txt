# The tuner daemon: a thin DDS shell around the job engine (services/tuner/job).
if(NOT SINTONIA_WITH_DDS)
  return()
endif()
add_library(sintonia_tuner_node STATIC tuner_node.cc)
target_include_directories(sintonia_tuner_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sintonia_tuner_node PUBLIC sintonia_tuner_job sintonia_tuner_journal sintonia_transport
                      PRIVATE sintonia_controller_node sintonia_recorder_io sintonia_tuner_report sintonia_wall_clock
                              sintonia_log)
sintonia_strict(sintonia_tuner_node)

add_executable(sintonia-tuner tuner_main.cc)
target_link_libraries(sintonia-tuner PRIVATE sintonia_tuner_node sintonia_daemon sintonia_log)
sintonia_strict(sintonia-tuner)
install(TARGETS sintonia-tuner RUNTIME DESTINATION bin)
