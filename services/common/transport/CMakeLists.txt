# The transport: a narrow typed interface (pure std, with the in-process backend for unit tests)
# and, with DDS, the Fast DDS and Cyclone DDS backends. Vendor headers stay in fast/ and cyclone/;
# include/sintonia/transport/ is what services see.
add_library(sintonia_transport_core STATIC src/transport.cc src/flags.cc src/topic_registry.cc src/inproc_transport.cc
            src/sender.cc)
target_include_directories(sintonia_transport_core PUBLIC include)
target_link_libraries(sintonia_transport_core PUBLIC sintonia_wire sintonia_cli_args)
sintonia_strict(sintonia_transport_core)

if(SINTONIA_WITH_DDS)
  # The checks of the DDS Security files before a vendor sees them (OpenSSL, as the vendors' plugins).
  find_package(OpenSSL REQUIRED)
  add_library(sintonia_transport_security STATIC src/security.cc)
  target_link_libraries(sintonia_transport_security PUBLIC sintonia_transport_core PRIVATE OpenSSL::Crypto)
  sintonia_strict(sintonia_transport_security)

  add_library(sintonia_transport_fast STATIC fast/fast_transport.cc)
  target_link_libraries(sintonia_transport_fast PRIVATE sintonia_transport_security sintonia_idl_fast)
  sintonia_strict(sintonia_transport_fast)

  add_library(sintonia_transport_cyclone STATIC cyclone/cyclone_transport.cc)
  target_link_libraries(sintonia_transport_cyclone PRIVATE sintonia_transport_security sintonia_idl_cyclone)
  sintonia_strict(sintonia_transport_cyclone)

  # What services link: make_transport() and the command-line flags.
  add_library(sintonia_transport STATIC src/factory.cc)
  target_include_directories(sintonia_transport PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})  # the backends' headers
  target_link_libraries(sintonia_transport PUBLIC sintonia_transport_core
                        PRIVATE sintonia_transport_fast sintonia_transport_cyclone)
  target_compile_definitions(sintonia_transport PRIVATE SINTONIA_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy")
  sintonia_strict(sintonia_transport)
endif()

if(SINTONIA_WITH_DDS)
  add_executable(bench_transport bench/bench_transport.cc)
  target_link_libraries(bench_transport PRIVATE sintonia_transport sintonia_test_support)
  target_compile_definitions(bench_transport PRIVATE SINTONIA_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy")
  sintonia_strict(bench_transport)
endif()

if(SINTONIA_WITH_DDS)
  add_executable(sintonia-demo demo/sintonia_demo.cc)
  target_link_libraries(sintonia-demo PRIVATE sintonia_transport)
  sintonia_strict(sintonia-demo)
endif()
