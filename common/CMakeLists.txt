# The project's vocabulary (namespace ariadne): scenes, collision checks, cells, errors, settings
# files, addresses, histograms, the device capability record.
add_library(ariadne_common
  src/address.cpp
  src/cell.cpp
  src/collision.cpp
  src/collision_boxes.cpp
  src/collision_parts.cpp
  src/triangle_tree.cpp
  src/histogram.cpp
  src/input_file.cpp
  src/mesh_io.cpp
  src/scene.cpp
  src/scene_heading.cpp
  src/yaml_numbers.cpp
)
add_library(ariadne::common ALIAS ariadne_common)
configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/gen/ariadne/common/version.h @ONLY)
target_include_directories(ariadne_common PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                 $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/gen>
                                                 $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# yaml-cpp is public: yaml_numbers.h reads settings files in the header.
target_link_libraries(ariadne_common
  PUBLIC Eigen3::Eigen yaml-cpp
  PRIVATE fcl tinyxml2::tinyxml2 $<BUILD_INTERFACE:ariadne_warnings>)
ariadne_install_module(ariadne_common common)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/gen/ariadne/common/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ariadne/common
        COMPONENT dev)
