#include "ariadne/common/cell.h"

namespace ariadne {

const char* toString(CellClass c) noexcept {
  switch (c) {
    case CellClass::Channel: return "channel";
    case CellClass::Free: return "free";
    case CellClass::Obstacle: return "obstacle";
  }
  return "?";
}

}  // namespace ariadne
