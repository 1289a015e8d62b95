# `cmake --install` rules for out-of-tree accelerators (plugins), included by the top-level
# CMakeLists.txt. Installs:
#   bin/accelbench                         (apps/CMakeLists.txt; exports its symbols)
#   include/accelbench/core/*.h            every header a plugin may include transitively
#   include/accelbench/accel/api/*.h       accelerator interface, registry, plugin ABI
#   lib/cmake/AccelBench/                  AccelBenchConfig.cmake (find_package(AccelBench)),
#                                          its version file, AccelBenchPlugin.cmake
# No library is installed: a plugin is headers only and resolves its references against the
# `accelbench` executable when it is loaded (see accel/api/plugin.h).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(ACCELBENCH_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/AccelBench)
set(ACCELBENCH_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/accelbench)

install(DIRECTORY ${PROJECT_SOURCE_DIR}/core/ DESTINATION ${ACCELBENCH_INSTALL_INCLUDEDIR}/core
        FILES_MATCHING PATTERN "*.h")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/accel/api/
        DESTINATION ${ACCELBENCH_INSTALL_INCLUDEDIR}/accel/api FILES_MATCHING PATTERN "*.h")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/accel/common/
        DESTINATION ${ACCELBENCH_INSTALL_INCLUDEDIR}/accel/common FILES_MATCHING PATTERN "*.h")

configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/AccelBenchConfig.cmake.in
  ${PROJECT_BINARY_DIR}/AccelBenchConfig.cmake
  INSTALL_DESTINATION ${ACCELBENCH_INSTALL_CMAKEDIR}
  PATH_VARS ACCELBENCH_INSTALL_INCLUDEDIR CMAKE_INSTALL_BINDIR)
# The plugin ABI, not the release, decides compatibility; the loader checks it at run time.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/AccelBenchConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES
  ${PROJECT_BINARY_DIR}/AccelBenchConfig.cmake
  ${PROJECT_BINARY_DIR}/AccelBenchConfigVersion.cmake
  ${CMAKE_CURRENT_LIST_DIR}/AccelBenchPlugin.cmake
  DESTINATION ${ACCELBENCH_INSTALL_CMAKEDIR})
