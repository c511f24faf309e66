# `sintonia tune` and the job commands (watch, jobs, abort, approve, reject): a pure part (flags to
# a TuningRequest, renderings of JobStatus/JobResult) and, with DDS, one binary per command.
add_library(sintonia_tune_args STATIC tune_args.cc)
target_include_directories(sintonia_tune_args PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sintonia_tune_args PUBLIC sintonia_wire PRIVATE sintonia_json sintonia_vrft sintonia_text sintonia_gain_text)
sintonia_strict(sintonia_tune_args)

sintonia_gtest(tune_args_test unit test/tune_args_test.cc)
target_link_libraries(tune_args_test PRIVATE sintonia_tune_args sintonia_test_support)

if(SINTONIA_WITH_DDS)
  # `sintonia X` execs sintonia-X from its own directory: build them beside the front end.
  foreach(_cmd tune watch jobs abort approve reject)
    add_executable(sintonia-${_cmd} tune_main.cc)
    target_link_libraries(sintonia-${_cmd} PRIVATE sintonia_tune_args sintonia_transport sintonia_json sintonia_wall_clock)
    target_compile_definitions(sintonia-${_cmd} PRIVATE SINTONIA_TUNE_CMD="${_cmd}")
    set_target_properties(sintonia-${_cmd} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${SINTONIA_COMMAND_DIR})
    sintonia_strict(sintonia-${_cmd})
    install(TARGETS sintonia-${_cmd} RUNTIME DESTINATION bin)
  endforeach()
endif()
