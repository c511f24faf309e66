# The recorder's user commands: sintonia-record (info, export, recover, dataset), and
# sintonia_recorder_cli, the text and JSON renderings of `info`.
add_library(sintonia_recorder_cli STATIC src/render.cc)
target_include_directories(sintonia_recorder_cli PUBLIC include)
target_link_libraries(sintonia_recorder_cli PUBLIC sintonia_recorder_core PRIVATE sintonia_json)
sintonia_strict(sintonia_recorder_cli)

add_executable(sintonia-record sintonia_record_main.cc)
target_link_libraries(sintonia-record PRIVATE sintonia_recorder_cli sintonia_recorder_io sintonia_json sintonia_cli_args)
set_target_properties(sintonia-record PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${SINTONIA_COMMAND_DIR})
install(TARGETS sintonia-record RUNTIME DESTINATION bin)
sintonia_strict(sintonia-record)
