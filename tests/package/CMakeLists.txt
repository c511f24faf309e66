# The installed host and the Debian package (label package): an install into a scratch prefix
# (fixture sintonia_prefix), its units verified, the library used by a project outside Sintonia
# through CMake and through pkg-config, and the .deb built, inspected and extracted (not installed).
# Each install of the whole build holds the lock build_tree_install (both write the build's
# install_manifest.txt).
set(prefix ${CMAKE_CURRENT_BINARY_DIR}/prefix)
add_test(NAME package_install
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR} ${prefix} ${PROJECT_VERSION})
set_tests_properties(package_install PROPERTIES FIXTURES_SETUP sintonia_prefix RESOURCE_LOCK build_tree_install)

add_test(NAME package_units COMMAND bash ${PROJECT_SOURCE_DIR}/deploy/systemd/verify.sh --installed ${prefix}/lib/systemd/system)
foreach(mode cmake pkgconfig)
  add_test(NAME package_consumer_${mode}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer_test.sh ${mode} ${prefix} ${CMAKE_CURRENT_BINARY_DIR}/consumer-${mode})
endforeach()
set_tests_properties(package_units package_consumer_cmake package_consumer_pkgconfig PROPERTIES FIXTURES_REQUIRED sintonia_prefix)

add_test(NAME package_deb
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deb_test.sh ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/deb ${PROJECT_VERSION})
set_tests_properties(package_deb PROPERTIES RESOURCE_LOCK build_tree_install)

set_tests_properties(package_install package_units package_consumer_cmake package_consumer_pkgconfig package_deb
                     PROPERTIES LABELS package SKIP_RETURN_CODE 77 TIMEOUT 300)
