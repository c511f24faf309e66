# The tuner's commands, each a sintonia-X program that `sintonia X` runs:
#   design, evaluate (offline: CSV data and a design spec; sintonia_tuner_cli);
#   tune, watch, jobs, abort, approve, reject (the tuner daemon's jobs over DDS; sintonia_tune_args
#   turns flags into a TuningRequest and renders JobStatus/JobResult, pure);
#   campaign (those jobs over a set of assets, services/tuner/campaign).
add_library(sintonia_tuner_cli STATIC src/spec.cc src/csv.cc src/commands.cc)
target_include_directories(sintonia_tuner_cli PUBLIC include)
target_link_libraries(sintonia_tuner_cli PUBLIC sintonia_vrft_sim sintonia_config PRIVATE sintonia_json sintonia_text sintonia_cli_args)
sintonia_strict(sintonia_tuner_cli)

add_library(sintonia_tune_args STATIC src/tune_args.cc)
target_include_directories(sintonia_tune_args PUBLIC include)
target_link_libraries(sintonia_tune_args PUBLIC sintonia_wire sintonia_cli_args sintonia_json PRIVATE sintonia_config sintonia_vrft sintonia_text sintonia_gain_text)
sintonia_strict(sintonia_tune_args)

foreach(_cmd design evaluate)
  add_executable(sintonia-${_cmd} src/command_main.cc)
  target_link_libraries(sintonia-${_cmd} PRIVATE sintonia_tuner_cli)
  target_compile_definitions(sintonia-${_cmd} PRIVATE SINTONIA_TUNER_CMD="${_cmd}")
  set_target_properties(sintonia-${_cmd} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${SINTONIA_COMMAND_DIR})
  sintonia_strict(sintonia-${_cmd})
  install(TARGETS sintonia-${_cmd} RUNTIME DESTINATION bin)
endforeach()

if(SINTONIA_WITH_DDS)
  foreach(_cmd tune watch jobs abort approve reject)
    add_executable(sintonia-${_cmd} src/tune_main.cc)
    target_link_libraries(sintonia-${_cmd} PRIVATE sintonia_tune_args sintonia_transport sintonia_json sintonia_text sintonia_wall_clock)
    target_compile_definitions(sintonia-${_cmd} PRIVATE SINTONIA_TUNE_CMD="${_cmd}")
    set_target_properties(sintonia-${_cmd} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${SINTONIA_COMMAND_DIR})
    sintonia_strict(sintonia-${_cmd})
    install(TARGETS sintonia-${_cmd} RUNTIME DESTINATION bin)
  endforeach()
  # `sintonia campaign`: one recipe over a fleet, canary and waves (the pure part: ../campaign).
  add_executable(sintonia-campaign src/campaign_main.cc)
  target_link_libraries(sintonia-campaign PRIVATE sintonia_campaign sintonia_transport sintonia_json sintonia_text sintonia_wall_clock)
  set_target_properties(sintonia-campaign PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${SINTONIA_COMMAND_DIR})
  sintonia_strict(sintonia-campaign)
  install(TARGETS sintonia-campaign RUNTIME DESTINATION bin)
endif()

sintonia_gtest(tuner_cli_test unit test/cli_test.cc)
target_link_libraries(tuner_cli_test PRIVATE sintonia_tuner_cli sintonia_test_support)
target_include_directories(tuner_cli_test PRIVATE ${PROJECT_SOURCE_DIR}/services/tuner/core/test)  # test_util.h

sintonia_gtest(tune_args_test unit test/tune_args_test.cc)
target_link_libraries(tune_args_test PRIVATE sintonia_tune_args sintonia_test_support)
