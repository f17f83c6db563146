# The guidance methods of the papers (local channels, attracting balls, PRM path), the renderer
# and the safety filter every force passes through (docs/guidance.md).
add_library(ariadne_guidance
  src/cell_model.cpp
  src/channel_guidance.cpp
  src/clearance.cpp
  src/local_path.cpp
  src/mapping.cpp
  src/options.cpp
  src/path_ball.cpp
  src/safety.cpp
)
add_library(ariadne::guidance ALIAS ariadne_guidance)
target_include_directories(ariadne_guidance PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ariadne_guidance PUBLIC ariadne::common PRIVATE CLI11::CLI11 ariadne_warnings)
