# The wire contract. Everything derived from sintonia.idl is generated here, into the build tree:
#   gen/sintonia/wire/  project-owned structs and the per-vendor field lists (idl/wiregen.py)
#   fast/               fastddsgen's C++ classes and PubSubTypes
#   cyclone/            idlc's C structs and topic descriptors
set(idl_file ${CMAKE_CURRENT_SOURCE_DIR}/sintonia.idl)
set(wire_dir ${CMAKE_CURRENT_BINARY_DIR}/gen/sintonia/wire)
set(wire_outputs
  ${wire_dir}/types.h
  ${wire_dir}/fast_decls.inc ${wire_dir}/fast_fields.inc
  ${wire_dir}/cyclone_decls.inc ${wire_dir}/cyclone_fields.inc)
add_custom_command(
  OUTPUT ${wire_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${wire_dir}
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/wiregen.py ${idl_file} ${wire_dir}
  DEPENDS ${idl_file} ${CMAKE_CURRENT_SOURCE_DIR}/wiregen.py
  COMMENT "wiregen: project wire structs from sintonia.idl"
  VERBATIM)
add_custom_target(sintonia_wire_gen DEPENDS ${wire_outputs})

# Pure: std only. Every service and test sees the wire through these structs.
add_library(sintonia_wire INTERFACE)
add_dependencies(sintonia_wire sintonia_wire_gen)
target_include_directories(sintonia_wire INTERFACE ${CMAKE_CURRENT_BINARY_DIR}/gen)

if(SINTONIA_WITH_DDS)
  find_program(FASTDDSGEN fastddsgen REQUIRED)
  find_program(IDLC idlc REQUIRED)

  set(fast_dir ${CMAKE_CURRENT_BINARY_DIR}/fast)
  set(fast_outputs ${fast_dir}/sintonia.h ${fast_dir}/sintonia.cxx
                   ${fast_dir}/sintoniaPubSubTypes.h ${fast_dir}/sintoniaPubSubTypes.cxx)
  # fastddsgen exits 255 when the output folder is missing, and keeps stale files without -replace.
  add_custom_command(
    OUTPUT ${fast_outputs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${fast_dir}
    COMMAND ${FASTDDSGEN} -replace -d ${fast_dir} ${idl_file}
    DEPENDS ${idl_file} sintonia_wire_gen
    COMMENT "fastddsgen: Fast DDS bindings"
    VERBATIM)
  add_library(sintonia_idl_fast STATIC ${fast_dir}/sintonia.cxx ${fast_dir}/sintoniaPubSubTypes.cxx)
  target_include_directories(sintonia_idl_fast PUBLIC ${fast_dir})
  target_link_libraries(sintonia_idl_fast PUBLIC fastrtps fastcdr)
  set_target_properties(sintonia_idl_fast PROPERTIES POSITION_INDEPENDENT_CODE ON)

  set(cyclone_dir ${CMAKE_CURRENT_BINARY_DIR}/cyclone)
  add_custom_command(
    OUTPUT ${cyclone_dir}/sintonia.h ${cyclone_dir}/sintonia.c
    COMMAND ${CMAKE_COMMAND} -E make_directory ${cyclone_dir}
    COMMAND ${IDLC} -x final -o ${cyclone_dir} ${idl_file}
    DEPENDS ${idl_file} sintonia_wire_gen
    COMMENT "idlc: Cyclone DDS bindings"
    VERBATIM)
  add_library(sintonia_idl_cyclone STATIC ${cyclone_dir}/sintonia.c)
  target_include_directories(sintonia_idl_cyclone PUBLIC ${cyclone_dir})
  target_link_libraries(sintonia_idl_cyclone PUBLIC CycloneDDS::ddsc)
  set_target_properties(sintonia_idl_cyclone PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()

# Protobuf schemas (recordings, journals) are pure and always built.
add_subdirectory(proto)
