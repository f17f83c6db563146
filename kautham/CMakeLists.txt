# Kautham's own problem files read as scenes: <Problem> with URDF robots and obstacles (urdfdom),
# Open Inventor models (Coin3D), other meshes (assimp) (docs/scenes.md).
add_library(ariadne_kautham
  src/meshes.cpp
  src/problem.cpp
  src/urdf_body.cpp
)
add_library(ariadne::kautham ALIAS ariadne_kautham)
target_include_directories(ariadne_kautham PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_include_directories(ariadne_kautham SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
target_link_libraries(ariadne_kautham PUBLIC ariadne::common
                                      PRIVATE Coin::Coin assimp::assimp ${urdfdom_LIBRARIES} tinyxml2::tinyxml2
                                              $<BUILD_INTERFACE:ariadne_warnings>)
ariadne_install_module(ariadne_kautham kautham)
