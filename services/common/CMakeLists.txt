# Shared libraries: pure signal math and controller classes, and the transport.
add_subdirectory(signal)
add_subdirectory(control)
if(SINTONIA_WITH_DDS)
  add_subdirectory(transport)
endif()
