# Installs the systemd units (sintonia_units, from deploy/CMakeLists.txt) for the prefix of this
# install: the source units name /usr/local (bin/ in ExecStart=, share/doc/ in Documentation=),
# the installed ones CMAKE_INSTALL_PREFIX. A /usr install (the Debian package) puts them in
# Debian's /lib/systemd/system, any other in PREFIX/lib/systemd/system (systemd reads
# /usr/local/lib/systemd/system too).
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(unit_dir /lib/systemd/system)
else()
  set(unit_dir ${CMAKE_INSTALL_PREFIX}/lib/systemd/system)
endif()
foreach(unit IN LISTS sintonia_units)
  get_filename_component(name ${unit} NAME)
  file(READ ${unit} text)
  string(REPLACE "/usr/local/" "${CMAKE_INSTALL_PREFIX}/" text "${text}")
  file(WRITE ${sintonia_units_staging}/${name} "${text}")
  file(INSTALL ${sintonia_units_staging}/${name} DESTINATION ${unit_dir}
       PERMISSIONS OWNER_READ OWNER_WRITE GROUP_READ WORLD_READ)
endforeach()
