# Deployment of a Linux board: the systemd unit, the sysusers file, the default options, and the
# .deb (CPack): `cpack -G DEB` in build/linux-sbc gives mwd-probe_<version>_arm64.deb.
install(FILES mwd-probe.service DESTINATION lib/systemd/system)
install(FILES mwd-probe.sysusers.conf DESTINATION lib/sysusers.d RENAME mwd-probe.conf)
install(FILES mwd-probe.default DESTINATION /etc/default RENAME mwd-probe)
install(FILES ${CMAKE_SOURCE_DIR}/docs/linux-sbc.md ${CMAKE_SOURCE_DIR}/firmware/can/mwd_probe.dbc
        DESTINATION share/doc/mwd-probe)
configure_file(postinst.in ${CMAKE_CURRENT_BINARY_DIR}/postinst @ONLY)
configure_file(prerm.in ${CMAKE_CURRENT_BINARY_DIR}/prerm @ONLY)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME mwd-probe)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_PACKAGE_CONTACT "mwd-probe maintainers <mwd-probe@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "MWD directional probe firmware for a Linux SBC (SocketCAN, spidev, libgpiod)")
set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE ${MWD_LINUX_ARCH})
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libgpiod2 (>= 1.6), libc6, libstdc++6, systemd")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "can-utils, iproute2")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${CMAKE_CURRENT_BINARY_DIR}/postinst ${CMAKE_CURRENT_BINARY_DIR}/prerm
    ${CMAKE_CURRENT_SOURCE_DIR}/conffiles)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_STRIP_FILES ON)
include(CPack)
