#pragma once
// The memory checks live in core (core/memory_budget.h) so that the mesh readers can use them too; sessions
// name them here.

#include "core/memory_budget.h"

namespace scanpaint::session {

using scanpaint::available_memory_bytes;
using scanpaint::check_bytes_fit;
using scanpaint::check_mesh_fits;
using scanpaint::estimate_paint_bytes;
using scanpaint::format_bytes;
using scanpaint::kPaintBytesPerFace;
using scanpaint::kPaintBytesPerVertex;

}  // namespace scanpaint::session
