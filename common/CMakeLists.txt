# The project's vocabulary (namespace ariadne): scenes, collision checks, cells, errors, settings
# files, addresses, histograms, the device capability record.
add_library(ariadne_common
  src/address.cpp
  src/cell.cpp
  src/collision.cpp
  src/collision_parts.cpp
  src/triangle_tree.cpp
  src/histogram.cpp
  src/input_file.cpp
  src/mesh_io.cpp
  src/scene.cpp
  src/yaml_numbers.cpp
)
add_library(ariadne::common ALIAS ariadne_common)
target_include_directories(ariadne_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# yaml-cpp is public: yaml_numbers.h reads settings files in the header.
target_link_libraries(ariadne_common
  PUBLIC Eigen3::Eigen yaml-cpp
  PRIVATE fcl tinyxml2::tinyxml2 ariadne_warnings)
