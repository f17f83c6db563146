add_library(ariadne_common
  src/cell.cpp
  src/collision.cpp
  src/guidance/cell_model.cpp
  src/guidance/channel_guidance.cpp
  src/guidance/local_path.cpp
  src/guidance/mapping.cpp
  src/guidance/path_ball.cpp
  src/guidance/safety.cpp
  src/mesh_io.cpp
  src/scene.cpp
)
target_include_directories(ariadne_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ariadne_common
  PUBLIC Eigen3::Eigen
  PRIVATE fcl tinyxml2::tinyxml2 ariadne_warnings)
