# Recorder: crash-safe MCAP recordings of every loop (issue 5).
#   sintonia_recorder_core  pure: MCAP writer/reader/recover, drop accounting, recorder, reading back
#                           (inspection, loops, dataset selection, export)
#                           (std + protobuf + zstd + lz4 + zlib's CRC-32; no DDS, no clocks, no threads)
#   sintonia_recorder_io    POSIX files: a ByteSink on a file with fdatasync, a FileSystem
#   sintonia-record         the user commands (cli/: info, export, recover, dataset; the renderings
#                           of info in sintonia_recorder_cli)
#   sintonia_recorder_node  (DDS) the thin shell over these (node/); sintonia-recorder its daemon (daemon/)
find_library(SINTONIA_ZSTD_LIB zstd REQUIRED)
find_library(SINTONIA_LZ4_LIB lz4 REQUIRED)

add_library(sintonia_recorder_core STATIC
  core/src/mcap_format.cc
  core/src/compression.cc
  core/src/mcap_writer.cc
  core/src/mcap_reader.cc
  core/src/recover.cc
  core/src/protobuf_schema.cc
  core/src/gap_tracker.cc
  core/src/loop_file.cc
  core/src/recorder.cc
  core/src/inspection.cc
  core/src/loop_recording.cc
  core/src/loop_directory.cc
  core/src/log_rate_limiter.cc
  core/src/dataset.cc
  core/src/dataset_export.cc
  core/src/dataset_chunks.cc
)
target_include_directories(sintonia_recorder_core PUBLIC core/include)
target_link_libraries(sintonia_recorder_core PUBLIC sintonia_proto sintonia_wire protobuf::libprotobuf
  PRIVATE ${SINTONIA_ZSTD_LIB} ${SINTONIA_LZ4_LIB} ZLIB::ZLIB)
sintonia_strict(sintonia_recorder_core)

add_library(sintonia_recorder_io STATIC io/src/posix_file.cc)
target_include_directories(sintonia_recorder_io PUBLIC io/include)
target_link_libraries(sintonia_recorder_io PUBLIC sintonia_recorder_core)
sintonia_strict(sintonia_recorder_io)

add_subdirectory(cli)
add_subdirectory(test)
add_subdirectory(bench)
if(SINTONIA_WITH_DDS)
  add_subdirectory(node)
  add_subdirectory(daemon)
endif()
