# The host's files beside the programs, for `cmake --install build --prefix P` and the Debian
# package: the PKI script and its roles, the systemd units, example configuration and the deploy
# documents (deploy/systemd/README.md: installing a host).
install(PROGRAMS security/sintonia-pki hosts/sintonia-hosts DESTINATION bin)
# Where sintonia-pki looks for its roles when it runs from PREFIX/bin.
install(FILES security/roles.conf DESTINATION share/sintonia/security)
install(FILES systemd/sintonia.env fleet/fleet.conf fastdds_loopback.xml cyclonedds_loopback.xml
        DESTINATION share/sintonia/examples)
install(FILES systemd/README.md DESTINATION share/doc/sintonia/systemd)
install(FILES security/README.md DESTINATION share/doc/sintonia/security)
install(FILES fleet/README.md DESTINATION share/doc/sintonia/fleet)

if(SINTONIA_WITH_DDS)
  # The units, rewritten at install time for the prefix of that install (install_units.cmake).
  set(units)
  foreach(daemon plantsim controller recorder tuner)
    list(APPEND units ${CMAKE_CURRENT_SOURCE_DIR}/systemd/sintonia-${daemon}.service)
  endforeach()
  install(CODE "set(sintonia_units \"${units}\")
set(sintonia_units_staging \"${CMAKE_CURRENT_BINARY_DIR}/units\")")
  install(SCRIPT systemd/install_units.cmake)
endif()

# The Debian package: `cpack --config build/CPackConfig.cmake` writes sintonia_VERSION_ARCH.deb
# (the version is project()'s). Installed in /usr (units in /lib/systemd/system); its maintainer scripts (debian/) make the
# sintonia user and /var/lib/sintonia and never enable or start a unit.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME sintonia)
set(CPACK_PACKAGE_CONTACT "The Sintonia authors")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "distributed real-time controller tuning by VRFT over DDS")
set(CPACK_PACKAGE_DESCRIPTION "The Sintonia daemons (sintonia-tuner, sintonia-plantsim, sintonia-controller,
sintonia-recorder) with their systemd units, the sintonia commands, the sintonia-pki DDS Security
tool, and the VRFT design library (static, with CMake and pkg-config files).")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# What dpkg-shlibdeps cannot see: sintonia-pki runs openssl, the maintainer scripts adduser, and
# the tuner's reports load PLplot's cairo driver at run time.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "openssl, adduser, plplot-driver-cairo")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "libeigen3-dev")  # to build against the VRFT library
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/postinst ${CMAKE_CURRENT_SOURCE_DIR}/debian/prerm
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_STRIP_FILES ON)  # the programs without their debug information (the build keeps it)
include(CPack)
