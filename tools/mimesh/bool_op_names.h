// The names of the boolean operations, one map for the command line and the CSG scenes.
#pragma once

#include <map>
#include <string>

#include "mi/sources/boolean_source.h"

namespace mi::cli {

/// The boolean operations by name: `mimesh boolean OP` (checked by CLI11) and the "op" of a CSG
/// scene's operator (docs/csg.md) take these names and no others.
const std::map<std::string, BoolOp>& boolOpNames();

}  // namespace mi::cli
