# The guidance methods of the papers (local channels, attracting balls, PRM path), the renderer
# and the safety filter every force passes through (docs/guidance.md).
add_library(ariadne_guidance
  src/cell_model.cpp
  src/channel_guidance.cpp
  src/clearance.cpp
  src/heading.cpp
  src/local_path.cpp
  src/mapping.cpp
  src/options.cpp
  src/path_ball.cpp
  src/safety.cpp
)
add_library(ariadne::guidance ALIAS ariadne_guidance)
target_include_directories(ariadne_guidance PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(ariadne_guidance PUBLIC ariadne::common PRIVATE $<BUILD_INTERFACE:CLI11::CLI11> $<BUILD_INTERFACE:ariadne_warnings>)
ariadne_install_module(ariadne_guidance guidance)
