# Install rules of the package other projects build on (docs/library.md): each module's library
# as ariadne::<name> in the export set ariadneTargets, its public headers under
# include/ariadne/<name>/, the tools, configs and docs, and what find_package(ariadne) and
# pkg-config read.
include(CMakePackageConfigHelpers)

# Module `target` (a folder with include/ariadne/<name>/) installed and exported as ariadne::<name>.
function(ariadne_install_module target name)
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
  install(TARGETS ${target} EXPORT ariadneTargets COMPONENT dev
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev)
  set_property(GLOBAL APPEND PROPERTY ARIADNE_PUBLIC_INCLUDE_DIRS ${CMAKE_CURRENT_SOURCE_DIR}/include)
endfunction()

# A command-line tool, installed into bin/.
function(ariadne_install_tool target)
  install(TARGETS ${target} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
endfunction()

# After every module: the export, the package config, pkg-config, configs, docs, LICENSE.
function(ariadne_install_package)
  set(cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/ariadne)
  install(EXPORT ariadneTargets NAMESPACE ariadne:: DESTINATION ${cmake_dir} COMPONENT dev)
  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/ariadneConfig.cmake.in
                                ${PROJECT_BINARY_DIR}/ariadneConfig.cmake INSTALL_DESTINATION ${cmake_dir})
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/ariadneConfigVersion.cmake
                                   COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/ariadneConfig.cmake ${PROJECT_BINARY_DIR}/ariadneConfigVersion.cmake
          DESTINATION ${cmake_dir} COMPONENT dev)
  file(RELATIVE_PATH ARIADNE_PC_TO_PREFIX ${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
  string(REGEX REPLACE "/$" "" ARIADNE_PC_TO_PREFIX "${ARIADNE_PC_TO_PREFIX}")
  configure_file(${PROJECT_SOURCE_DIR}/cmake/ariadne.pc.in ${PROJECT_BINARY_DIR}/ariadne.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/ariadne.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig COMPONENT dev)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/ariadne/configs
          COMPONENT runtime)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT runtime)
  install(FILES ${PROJECT_SOURCE_DIR}/LICENSE ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR}
          COMPONENT runtime)
endfunction()
